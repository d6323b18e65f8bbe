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
    # Plausible measurement ranges: a finite value beyond them is a sensor or transport fault
    # (spike, bit error) or a diverging plant; it is treated like NaN: fail-safe for that
    # step, counted in invalid_input_count, and no estimator sees it (docs/controllers.md).
    # The simulated sensors do not saturate: widen a range for a scenario that really
    # exceeds it. Only the signals the law reads are checked; every range must hold 0.
    # Peaks quoted: the roughest shipped scenario, wishbone_fe_iso_d (passive 0 A).
    sensor_range:
      a_s_mps2:         # body accelerometer: +-16 g, the widest common MEMS range; body
        min: -156.9     # accelerations stay below 2 g when driving (14 m/s^2 peak)
        max: 156.9
      z_def_m:          # deflection sensor: beyond the travel of any car into its end stops
        min: -0.10      # (sedan_mr stroke +-40 mm, wishbone +-60 mm at the wheel)
        max: 0.10
      v_def_mps:        # deflection rate: dampers see ~1 m/s on rough roads (1.7 m/s peak),
        min: -5.0       # 2-3 m/s at a kerb strike
        max: 5.0
      a_u_mps2:         # wheel (hub) accelerometer: +-100 g (15 g peak)
        min: -980.7
        max: 980.7
      v_s_mps:          # true body velocity (use_true_velocity): 1.0 m/s peak
        min: -5.0
        max: 5.0
      v_u_mps:          # true wheel velocity (use_true_velocity): 1.7 m/s peak
        min: -10.0
        max: 10.0
      z_s_m:            # true body position (use_true_velocity): twice the highest road bump (1 m)
        min: -2.0
        max: 2.0
