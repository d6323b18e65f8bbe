# One sample of the vehicle plant (7-DOF body on four quarter-car corners), published once per
# control period. SI units (REP 103). Body coordinates at the CG from static equilibrium:
# heave up, pitch nose down positive, roll left side up positive (docs/vehicle.md). Every
# per-corner array holds FL, FR, RL, RR in this order; its element is the quarter-car field of
# the same name in SuspensionState.msg (z_def = z_s - z_u, positive = extension; z_t = z_u - z_r).

std_msgs/Header header       # stamp = simulation time of this sample; frame_id = plant frame
uint64 seq                   # control-step index k, 0 at scenario start; commands echo it
float64 t_s                  # simulation time [s]
string plant                 # vehicle preset name, e.g. "vehicle_sedan"

# Body (sprung mass) at the CG
float64 x_m                  # body block distance along the road [m]
float64 speed_mps            # body block vehicle speed [m/s]
float64 heave_m              # heave displacement [m]
float64 heave_rate_mps       # heave velocity [m/s]
float64 heave_acc_mps2       # heave acceleration [m/s^2]
float64 pitch_rad            # pitch angle, nose down positive [rad]
float64 pitch_rate_radps     # pitch rate [rad/s]
float64 pitch_acc_radps2     # pitch acceleration [rad/s^2]
float64 roll_rad             # roll angle, left side up positive [rad]
float64 roll_rate_radps      # roll rate [rad/s]
float64 roll_acc_radps2      # roll acceleration [rad/s^2]
float64 a_x_mps2             # imposed longitudinal acceleration, forward positive [m/s^2]
float64 a_y_mps2             # imposed lateral acceleration, left positive [m/s^2]
float64 arb_front_n          # front anti-roll bar force [N]
float64 arb_rear_n           # rear anti-roll bar force [N]

# Corners FL, FR, RL, RR: body at the strut top, wheel, road
float64[4] z_s_m             # body displacement at the corner [m]
float64[4] v_s_mps           # body velocity at the corner [m/s]
float64[4] a_s_mps2          # body acceleration at the corner [m/s^2] (a strut-top accelerometer)
float64[4] z_u_m             # wheel displacement [m]
float64[4] v_u_mps           # wheel velocity [m/s]
float64[4] a_u_mps2          # wheel acceleration [m/s^2]
float64[4] z_r_m             # road height under the tire [m]
float64[4] wheel_x_m         # distance the wheel has travelled along its track [m] (quarter-car x_m)
float64[4] wheel_speed_mps   # speed of the wheel along the road [m/s] (quarter-car speed_mps)
float64[4] z_def_m           # suspension deflection z_s - z_u [m] (positive = extension)
float64[4] v_def_mps         # suspension deflection rate [m/s]
float64[4] z_t_m             # tire deflection z_u - z_r [m]

# Corner forces, vertical, acting on the body unless noted [N]
float64[4] spring_force_n    # suspension spring (incl. end stops), positive pushes body up [N]
float64[4] damper_force_n    # damper force (vertical), positive = resists extension [N]
float64[4] tire_force_n      # dynamic tire force on the wheel (relative to static load) [N]
float64[4] chassis_force_n   # total vertical force on the body at the corner, incl. the anti-roll bar [N]

# Damper currents
float64[4] current_a         # effective damper current after the coil lag [A]
float64[4] command_a         # command being applied this step, after clamping [A]

# Flags
bool[4] wheel_contact        # false while the tire is lifted off the road
bool[4] end_stop_active      # true while the stroke is beyond a bump/rebound stop
