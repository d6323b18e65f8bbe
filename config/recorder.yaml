# Recorder node (suspension_sim.nodes.recorder_node): what to record and how.
# Use: recorder --ros-args --params-file config/recorder.yaml -p output:=runs/my_run
recorder:
  ros__parameters:
    # Bag directory to create; empty = ./suspension_<UTC date_time>. Missing parent folders
    # are created (as ros2 bag record -o does); an existing folder must be empty.
    output: ""
    topics: [/suspension/state, /suspension/command, /suspension/status, /suspension/stress, /clock]
    # Explicit types let the recorder subscribe before the simulator starts, so the first
    # states of a lockstep run are never missed. Topics not listed here are typed from
    # the ROS graph once a publisher appears.
    topic_types:
      - /suspension/state=suspension_msgs/msg/SuspensionState
      - /suspension/command=suspension_msgs/msg/DamperCommand
      - /suspension/status=suspension_msgs/msg/SimStatus
      - /suspension/stress=suspension_msgs/msg/ComponentStress   # FE plant only; no channel otherwise
      - /clock=rosgraph_msgs/msg/Clock
    # Close the bag when the run ends: FINISHED, ABORTED or FAULT status, or the simulator
    # gone from the graph. One bag, one run: a reset before the end closes the bag and the
    # recording goes on in <output>_run<run_id> beside it (a reset storm keeps its last run).
    stop_on_finished: true
    # Time after the end status to still record the commands answering the last states
    # (a command arrives within one control period; 0.5 s is generous on a loaded PC).
    finish_grace_s: 0.5
    # A simulator that crashed leaves the graph without an end status: close the bag when
    # its status/state publishers have been gone this long. Fast DDS notices a killed
    # process only when its lease (20 s by default) runs out; a clean exit at once.
    simulator_lost_timeout_s: 2.0
    # zstd: best ratio at a CPU cost still far below one core at 5 kHz; lz4: faster, bigger.
    compression: zstd
    # 1 MiB uncompressed, rosbag2's order of magnitude: about 4000 states per chunk.
    chunk_size_bytes: 1048576
    # A SIGKILL loses at most this much recording (the chunk in progress).
    flush_period_s: 1.0
    # Subscription queue per topic: 10000 messages = 2 s of 5 kHz states that a stalled
    # recorder (loaded PC) absorbs without loss; costs about 3 MB per topic when full.
    queue_depth: 10000
