# Cornering at 80 km/h on an ISO 8608 class B road (coherent left/right tracks): a step steer
# to 0.5 g held 1.5 s, then a single lane change; roll control matters, heave/pitch ride too.
/**:
  ros__parameters:
    name: cornering
    vehicle: vehicle_sedan
    speed_mps: 22.222                  # 80 km/h
    duration_s: 6.0
    control_period_s: 0.001
    substeps: 10
    seed: 0
    handling:
      # step steer: 0.5 g (a brisk, still linear-tire corner) reached in 0.2 s (ISO 7401 asks for < 0.15 s
      # steering ramps; the lateral acceleration lags the wheel), held 1.5 s, released in 0.2 s
      - {axis: lateral, kind: ramp_hold, level_mps2: 4.9, start_s: 0.5, ramp_s: 0.2, hold_s: 1.5}
      # lane change: one 2.5 s period of +-4 m/s^2 (ISO 3888-2-like severity at this speed)
      - {axis: lateral, kind: sine, level_mps2: 4.0, start_s: 3.0, period_s: 2.5, cycles: 1}
    road:
      tracks: iso8608_coherent
      road: {type: iso8608, iso_class: B}   # good highway (ISO 8608 class B)
