# Test 2 of the MR study: ISO 8608 class D random road at 60 km/h, sedan MR corner.
simulator:
  ros__parameters:
    name: mr_test2_iso_d
    plant: sedan_mr
    speed_mps: 16.666666666666668    # 60 km/h
    duration_s: 10.0
    control_period_s: 0.001
    substeps: 10
    seed: 8608
    road:
      type: iso8608
      iso_class: D
      n_min_cpm: 0.011
      n_max_cpm: 2.83
      n_components: 1000
      fade_in_m: 5.0                 # cosine fade-in: no height step at the start
