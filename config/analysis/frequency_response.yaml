# Stepped-sine frequency-response map (SPEC sec. 4 and 7), read by
# suspension_sim.analysis.frequency_response and the suspension_freq_response tool.
/**:
  ros__parameters:
    f_min_hz: 0.1
    f_max_hz: 20.0
    n_frequencies: 60          # log-spaced between f_min_hz and f_max_hz
    amplitudes_m: [0.01, 0.02, 0.03]     # SPEC: 10, 20, 30 mm
    currents_a: [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]
    # Transient: max(settle_periods / f, settle_time_s). The slowest sedan_mr mode
    # (body, ~1.6 Hz, damping ratio >= 0.3 at 0 A) decays by > 99 % in 2 s; 3 s adds margin
    # for the 17 ms coil lag and for controllers' estimator windows.
    settle_periods: 1.0
    settle_time_s: 3.0
    # Harmonic fit over whole periods: at least fit_periods and at least min_fit_time_s.
    fit_periods: 2
    min_fit_time_s: 1.0
