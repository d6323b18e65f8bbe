# One sample of the suspension plant, published once per control period.
# SI units (REP 103). Vertical coordinates positive upwards, measured from static
# equilibrium (gravity cancels). z_def = z_s - z_u (positive = extension);
# z_t = z_u - z_r (positive = tire less compressed than at rest).

std_msgs/Header header       # stamp = simulation time of this sample; frame_id = plant frame
uint64 seq                   # control-step index k, 0 at scenario start; commands echo it
float64 t_s                  # simulation time [s]
string plant                 # plant/preset name, e.g. "sedan_mr", "wishbone_fe"

# Sprung mass (body / chassis node)
float64 z_s_m                # body displacement [m]
float64 v_s_mps              # body velocity [m/s]
float64 a_s_mps2             # body acceleration [m/s^2] (what a body accelerometer reads)

# Unsprung mass (wheel / wheel centre)
float64 z_u_m                # wheel displacement [m]
float64 v_u_mps              # wheel velocity [m/s]
float64 a_u_mps2             # wheel acceleration [m/s^2]

# Road and relative motions
float64 z_r_m                # road height under the tire [m]
float64 x_m                  # distance travelled along the road [m]
float64 speed_mps            # vehicle speed [m/s]
float64 z_def_m              # suspension deflection z_s - z_u [m] (positive = extension)
float64 v_def_mps            # suspension deflection rate [m/s]
float64 z_t_m                # tire deflection z_u - z_r [m]

# Forces, vertical, acting on the sprung mass unless noted [N]
float64 spring_force_n       # suspension spring (incl. end stops), positive pushes body up
float64 damper_force_n       # damper force F_d (vertical), positive = resists extension
float64 tire_force_n         # dynamic tire force on the wheel (relative to static load) [N]
float64 chassis_force_n      # total vertical suspension force on the chassis [N]

# Damper current
float64 current_a            # effective damper current after the coil lag [A]
float64 command_a            # command being applied this step, after clamping [A]

# Flags
bool wheel_contact           # false while the tire is lifted off the road
bool end_stop_active         # true while the stroke is beyond a bump/rebound stop
