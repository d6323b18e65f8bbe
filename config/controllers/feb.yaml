# FEB, frequency-estimation based (Lozoya-Santos et al.).
controller:
  ros__parameters:
    strategy: feb
    control_period_s: 0.001
    i_min_a: 0.0
    i_max_a: 2.5
    failsafe_current_a: 1.25  # not published: mid-range, firm enough for road holding, not harsh
    feb:
      # Soft bands [lo1, hi1, lo2, hi2] Hz, lo <= f < hi. From scripts/derive_feb_bands.py
      # (sedan_mr open-loop stepped-sine map at 0 and 2.5 A, 10/20/30 mm, balance of body
      # acceleration and tire deflection gains, comfort weight 0.5): hard 0.1-1.85 Hz (body
      # resonance) and 7.63-12.58 Hz (wheel hop), soft between and above, as SPEC sec. 5 says.
      # Rerun the script after changing the plant preset and paste its last line here.
      soft_bands_hz: [1.85, 7.63, 12.58, .inf]
      bandpass_low_hz: 0.3    # below the lowest body motion of interest (0.5 Hz); rejects offset/drift
      bandpass_high_hz: 25.0  # above the frequency-response range (0-20 Hz); rejects noise
      hysteresis_mps2: 0.05   # a little above accelerometer noise: tiny motion is not counted
      window_periods: 2       # averages 2 periods: reacts within ~2 periods, smooths mixed content
    sensor_range:  # plausible measurements the law reads; beyond = invalid like NaN, see mix1.yaml
      a_s_mps2:
        min: -156.9
        max: 156.9
