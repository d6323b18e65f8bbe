# Simulator status, published on every state change and at a low rate while running.

uint8 STATE_IDLE = 0         # loaded, waiting to start
uint8 STATE_RUNNING = 1
uint8 STATE_FINISHED = 2     # end of scenario reached: recorders may close
uint8 STATE_ABORTED = 3      # stopped before the end (shutdown, signal, error)
uint8 STATE_FAULT = 4        # stopped because the plant state went non-finite

std_msgs/Header header       # stamp = simulation time
uint8 state                  # one of STATE_*
string scenario              # scenario name
string plant                 # plant/preset name
string mode                  # "lockstep", "realtime" or "free"
string controller            # controller name seen on the last accepted command
uint32 run_id                # increments on every reset
uint64 step                  # control steps completed
float64 t_s                  # simulation time [s]
float64 duration_s           # scenario duration [s]

# Fault counters since the last reset
uint32 commands_accepted          # commands applied to the plant
uint32 commands_rejected_invalid   # NaN/inf/out-of-range current
uint32 commands_rejected_seq       # wrong sequence number
uint32 commands_rejected_foreign   # lockstep: from a publisher other than the controller the run locked onto
uint32 commands_previous_run       # answers to states of the run before the last reset (late, not a fault: not rejected)
uint32 command_timeouts            # times the fail-safe current was engaged
bool failsafe_active               # fail-safe current is being applied now
uint32 current_clamps              # steps whose applied current (the fail-safe) was clamped to the damper's range; out-of-range commands are rejected instead
# Timing of this run (suspension_sim/timing.py). Lateness and misses: realtime mode only (0 in
# lockstep and free mode, which have no schedule), how late each step was released against
# its absolute deadline. Command age: realtime and free mode. Percentiles are an upper bound
# within 2 % (the upper edge of the histogram bin holding them), never above the max.
uint32 deadline_misses             # steps released one control period or more late
float64 lateness_p50_s             # median step lateness [s]
float64 lateness_p99_s             # 99th percentile step lateness [s]
float64 lateness_max_s             # largest step lateness [s] (exact)
float64 command_age_p99_s          # 99th percentile age of the applied command, simulated [s]
float64 command_age_max_s          # oldest command applied, simulated [s] (exact)
float64 real_time_factor           # simulated seconds per wall second so far
uint32 other_state_publishers      # state-topic publishers on the graph besides this simulator (0 = graph to itself)
uint32 command_readers             # readers of the command topic on this simulator's graph when the run started, its own
                                   # included: a controller holds its first answer until its writer has matched as many
string message                     # human-readable note (last fault, reason for ABORTED)
