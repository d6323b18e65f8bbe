# Test 1 of the MR study: a 50 mm bump at 20 km/h, two bumps in a row, sedan MR corner.
# Bump chord and gap were not published: 3.5 m chord (the shortest standard chord) and a
# 10 m gap (1.8 s at 20 km/h, so the body motion mostly settles between the bumps).
simulator:
  ros__parameters:
    name: mr_test1_bump
    plant: sedan_mr
    speed_mps: 5.555555555555555     # 20 km/h
    duration_s: 5.0
    control_period_s: 0.001
    substeps: 10
    seed: 0
    road:
      type: half_sine
      height_m: 0.05
      length_m: 3.5
      start_m: 2.0
      count: 2
      gap_m: 10.0
