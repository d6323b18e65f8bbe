# One params file for the whole loop (launch/suspension_loop.launch.py, or each node with
# --params-file). Every value shown is a default; change what you need.
simulator:
  ros__parameters:
    scenario: mr_test2_iso_d      # config/scenarios/<name>.yaml, or a path to a scenario file
    mode: lockstep                # lockstep | realtime | free
    real_time_factor: 1.0         # realtime mode only
    command_timeout_s: 1.0        # wall time without a command before the fail-safe current
    failsafe_current_a: 0.0       # an MR damper without a command is unpowered: 0 A
    wait_for_subscribers: 2       # controller + recorder subscribe before the run starts
    shutdown_on_finish: true
controller:
  ros__parameters:
    # The law is the executable's (launch argument controller:=<law>_controller); with the
    # generic `controller` executable add `strategy: <law>` here.
    control_period_s: 0.001       # must equal the simulator's control period
recorder:
  ros__parameters:
    output: ""                    # empty: ./suspension_<UTC date_time>
    topics: [/suspension/state, /suspension/command, /suspension/status, /suspension/stress, /clock]
    stop_on_finished: true
