# Mix-1-sensor (Savaresi and Spelta): one body accelerometer.
controller:
  ros__parameters:
    strategy: mix1
    control_period_s: 0.001
    i_min_a: 0.0
    i_max_a: 2.5
    failsafe_current_a: 1.25  # not published: mid-range, firm enough for road holding, not harsh
    use_true_velocity: false  # zs' from the accelerometer, as on a car
    # Not published in the MR study. 0.1 Hz: drift-free, yet at the sedan body resonance
    # (1.5 Hz) the velocity estimate is within ~9 % (mostly phase lead, sqrt(2) w_c / w).
    integrator_cutoff_hz: 0.1
    mix1:
      # alpha not published in the MR study. 2 pi x 2 Hz: the hard/soft crossover of the
      # body-acceleration response of sedan_mr lies near sqrt(2) x body resonance (1.5 Hz).
      alpha_radps: 12.57
      variant: acceleration   # zs''^2 - alpha^2 zs'^2; "velocity" = the MR study's printed form
