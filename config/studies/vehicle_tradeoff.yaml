# The vehicle-level question of issue 30: where do modal Skyhook (with and without the load-transfer
# feed-forward) and per-corner continuous Skyhook stand on the comfort (a_v) / worst-corner road-holding
# trade-off of the sedan against one constant current at all four corners (0-2.5 A, the passive
# family)? Coherent two-track ISO 8608 roads, classes B and C at 60 and 90 km/h (4 s, 3 seeds), then the
# same roads under the cornering scenario's manoeuvre (its first 4 s: the step steer and half the lane
# change), and the two shipped vehicle scenarios. A few minutes on this 2-core machine:
#   suspension_study vehicle_tradeoff --out out/vehicle_tradeoff
study:
  ros__parameters:
    name: vehicle_tradeoff
    description: "Vehicle laws vs constant currents on vehicle_sedan."
    vehicles:
      presets: [vehicle_sedan]
      controllers:
        presets: [vehicle_modal_skyhook, vehicle_modal_skyhook_ff, vehicle_corner_skyhook]
        grids:
          vehicle_modal_skyhook:
            # heave sky damping halved and doubled around the per-corner equivalent (33.9 kN s/m)
            modal_skyhook.heave_n_s_per_m: [16950.0, 67800.0]
        # the passive family: 6 steps over the MR damper's range (SPEC sec. 5: 0-2.5 A)
        passive_currents_a: [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]
      roads:
        scenarios: [braking_over_bumps, cornering]
        iso8608:
          classes: [B, C]
          speeds_kph: [60.0, 90.0]
          seeds: 3
          duration_s: 4.0            # several body periods (1.2-1.5 Hz) after the 5 m fade-in
          handling_of: [cornering]   # each road also under the cornering manoeuvre
