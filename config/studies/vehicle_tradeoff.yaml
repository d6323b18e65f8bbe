# The vehicle-level question of issue 30: what does a vehicle law buy over the best passive damper at
# four corners? Modal Skyhook (with and without the load-transfer feed-forward) and per-corner
# continuous Skyhook on the comfort (a_v) / worst-corner road-holding trade-off of the sedan, against
# the quarter car's passive families at all four corners: one constant current (0-2.5 A), linear
# dampers over zeta (each axle's designed at the body load it carries) and the sedan_valved damper
# scaled. Coherent two-track ISO 8608 roads, classes B and C at 60 and 90 km/h (4 s, 3 seeds), then
# the same roads under the cornering scenario's manoeuvre (its first 4 s: the step steer and half the
# lane change), and the two shipped vehicle scenarios; the FE stress of the lower A-arm at each corner.
# Two vehicles: vehicle_sedan (sedan_mr corners, whose 0 A is already firmer than the passive comfort
# optimum) and vehicle_sedan_soft_mr (sedan_soft_mr corners, whose MR range brackets it).
# A few minutes on this 2-core machine:
#   suspension_study vehicle_tradeoff --out out/vehicle_tradeoff
study:
  ros__parameters:
    name: vehicle_tradeoff
    description: "Vehicle laws vs the passive families at four corners on vehicle_sedan and vehicle_sedan_soft_mr."
    vehicles:
      presets: [vehicle_sedan, vehicle_sedan_soft_mr]
      controllers:
        presets: [vehicle_modal_skyhook, vehicle_modal_skyhook_ff, vehicle_corner_skyhook]
        grids:
          vehicle_modal_skyhook:
            # heave sky damping halved and doubled around the per-corner equivalent (33.9 kN s/m)
            modal_skyhook.heave_n_s_per_m: [16950.0, 67800.0]
        # the MR damper at all four corners: 6 steps over its range (SPEC sec. 5: 0-2.5 A)
        passive_currents_a: [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]
        passive_families:
          # the best passive damper that could be fitted: sedan_mr's corner is at zeta ~0.6 at 0 A, its
          # comfort optimum near zeta 0.15, the road-holding one near 0.39 (config/studies/mr_tradeoff.yaml)
          linear: {zeta: [0.1, 0.15, 0.2, 0.3, 0.45, 0.6], rebound_to_compression: 1.0}
          valved: {damper: sedan_valved, force_scale: [0.5, 1.0, 2.0]}
      roads:
        scenarios: [braking_over_bumps, cornering]
        iso8608:
          classes: [B, C]
          speeds_kph: [60.0, 90.0]
          seeds: 3
          duration_s: 4.0            # several body periods (1.2-1.5 Hz) after the 5 m fade-in
          handling_of: [cornering]   # each road also under the cornering manoeuvre
      stress: {component: lower_a_arm, mode: quasi_static}
