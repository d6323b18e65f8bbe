# Street-sweeper study: category A bump (100 mm x 3.5 m) crossed at 5 km/h.
simulator:
  ros__parameters:
    name: sweeper_bump_a_5kph
    plant: sweeper
    speed_mps: 1.3888888888888888    # 5 km/h
    duration_s: 6.0
    control_period_s: 0.001
    substeps: 10
    seed: 0
    road:
      type: standard_bump
      standard_bump: sweeper_a
      start_m: 1.0
