# One params file for the vehicle loop (each node with --params-file): the 7-DOF vehicle
# simulator, the vehicle controller and the recorder. Every value shown is a default or the
# reason is given; change what you need.
vehicle_simulator:
  ros__parameters:
    scenario: braking_over_bumps  # config/vehicle_scenarios/<name>.yaml (or cornering), or a path; a change
                                  # applies at the next reset (/vehicle/reset)
    mode: lockstep                # lockstep (bit-identical to run_vehicle_offline) | realtime | free
    command_timeout_s: 1.0        # wall time without a valid command before the fail-safe current
    failsafe_current_a: 0.0       # an MR damper without a command is unpowered: 0 A, at all four corners
    wait_for_subscribers: 2       # controller + recorder subscribe before the run starts
    shutdown_on_finish: true
vehicle_controller:
  ros__parameters:
    strategy: modal_skyhook       # passive | corner (corner_strategy at each corner) | modal_skyhook; may be
                                  # changed while running (ros2 param set /vehicle_controller strategy corner)
    control_period_s: 0.001       # must equal the scenario's control period
recorder:
  ros__parameters:
    output: ""                    # empty: ./suspension_<UTC date_time>
    # recording a /vehicle/ topic makes the recorder follow the vehicle loop's /vehicle/status
    topics: [/vehicle/state, /vehicle/command, /vehicle/status, /clock]
    topic_types: [/vehicle/state=suspension_msgs/msg/VehicleState,
                  /vehicle/command=suspension_msgs/msg/VehicleCommand, /vehicle/status=suspension_msgs/msg/SimStatus]
    stop_on_finished: true
