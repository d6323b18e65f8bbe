# Four MR damper current commands from a vehicle controller, one per VehicleState.
# Arrays in FL, FR, RL, RR order; modes as DamperCommand.MODE_*.

std_msgs/Header header       # stamp copied from the answered state (simulation time)
uint64 seq                   # seq of the VehicleState this command answers
float64[4] current_a         # commanded damper currents FL, FR, RL, RR [A]
uint8[4] mode                # per corner: 0 soft, 1 hard, 2 continuous, 3 fail-safe (DamperCommand.MODE_*)
string controller            # law that produced it, e.g. "modal_skyhook", "corner:skyhook"
