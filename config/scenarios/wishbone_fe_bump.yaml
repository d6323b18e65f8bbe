# The flexible FE double-wishbone corner over a 50 mm half-sine bump at 20 km/h (the MR
# study's test 1 bump, once). Newmark substeps: 2 per 1 ms period (h = 0.5 ms) suffice
# for the unconditionally stable, second-order integrator (docs/fe_plant.md).
simulator:
  ros__parameters:
    name: wishbone_fe_bump
    plant: wishbone_fe
    speed_mps: 5.555555555555555     # 20 km/h
    duration_s: 3.0
    control_period_s: 0.001
    substeps: 2
    seed: 0
    road:
      type: half_sine
      height_m: 0.05
      length_m: 3.5
      start_m: 2.0
      count: 1
