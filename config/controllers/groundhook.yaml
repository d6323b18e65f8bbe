# Two-state Groundhook: hard if -zu' z_def' > 0, zu' = zs' - z_def'.
controller:
  ros__parameters:
    strategy: groundhook
    control_period_s: 0.001
    i_min_a: 0.0
    i_max_a: 2.5
    failsafe_current_a: 1.25  # not published: mid-range, firm enough for road holding, not harsh
    use_true_velocity: false
    integrator_cutoff_hz: 0.1  # see mix1.yaml
    sensor_range:  # plausible measurements the law reads; beyond = invalid like NaN, see mix1.yaml
      a_s_mps2:
        min: -156.9
        max: 156.9
      v_def_mps:
        min: -5.0
        max: 5.0
