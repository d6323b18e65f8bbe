# Stresses at the named recovery points of a component FE model, one sample per state.

std_msgs/Header header       # stamp = simulation time
uint64 seq                   # seq of the SuspensionState these stresses belong to
string model                 # component model name, e.g. "lower_a_arm"
string[] points              # recovery point names
float64[] axial_pa           # axial stress N/A [Pa]
float64[] bending_pa         # extreme-fibre bending stress M c / I [Pa]
float64[] shear_pa           # transverse shear stress [Pa]
float64[] von_mises_pa       # von Mises equivalent stress sqrt(s^2 + 3 t^2) [Pa]
