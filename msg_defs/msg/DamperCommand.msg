# MR damper current command from a controller, one per SuspensionState.

uint8 MODE_SOFT = 0          # law asks for I_min
uint8 MODE_HARD = 1          # law asks for I_max
uint8 MODE_CONTINUOUS = 2    # law outputs a current between the limits
uint8 MODE_FAILSAFE = 3      # measurements invalid: fail-safe current applied

std_msgs/Header header       # stamp copied from the answered state (simulation time)
uint64 seq                   # seq of the SuspensionState this command answers
float64 current_a            # commanded damper current [A]
string controller            # law that produced it, e.g. "feb", "mix1", "skyhook"
uint8 mode                   # one of MODE_*

# Diagnostics (NaN where the law has no such quantity)
float64 estimated_frequency_hz   # FEB: dominant body-motion frequency estimate [Hz]
float64 body_velocity_estimate_mps  # body velocity estimated from the accelerometer [m/s]
float64 switching_function       # value of the law's switching condition (sign decides)
uint32 invalid_input_count       # measurements rejected so far (NaN/inf/missing)
