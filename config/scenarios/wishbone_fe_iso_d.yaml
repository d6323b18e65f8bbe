# The flexible FE double-wishbone corner on an ISO 8608 class D road at 60 km/h (the MR
# study's test 2 road), for component stresses on a rough road.
simulator:
  ros__parameters:
    name: wishbone_fe_iso_d
    plant: wishbone_fe
    speed_mps: 16.666666666666668    # 60 km/h
    duration_s: 10.0
    control_period_s: 0.001
    substeps: 2
    seed: 8608
    road:
      type: iso8608
      iso_class: D
      n_min_cpm: 0.011
      n_max_cpm: 2.83
      n_components: 1000
      fade_in_m: 5.0                 # cosine fade-in: no height step at the start
