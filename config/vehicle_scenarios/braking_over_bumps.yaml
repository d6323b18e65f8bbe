# Braking at 0.6 g from 60 km/h over a bump across the lane, then a bump under the left wheels
# only: pitch (dive, then the axles meet the bumps one wheelbase apart), heave and roll at once.
/**:
  ros__parameters:
    name: braking_over_bumps
    vehicle: vehicle_sedan
    # 60 km/h held 1 s, then -5.88 m/s^2 (0.6 g, a firm stop; ABS-level braking is 0.9-1 g) to 10 km/h
    speed_profile: "0:16.667, 1.0:16.667, 3.361:2.778"
    duration_s: 5.0
    control_period_s: 0.001            # the ECU rate of the quarter-car scenarios
    substeps: 10
    handling:
      # the same deceleration as the speed profile, acting as load transfer through the CG height
      - {axis: longitudinal, kind: ramp_hold, level_mps2: -5.88, start_s: 1.0, ramp_s: 0.0, hold_s: 2.361}
    road:
      tracks: separate
      # 30 mm x 2 m half-sines (road undulations, patched potholes); the front axle reaches 24 m
      # at about 1.5 s (braking under way), the left-only one at 34 m near 2.5 s
      left_road: {type: half_sine, height_m: 0.03, length_m: 2.0, start_m: 24.0, count: 2, gap_m: 8.0}
      right_road: {type: half_sine, height_m: 0.03, length_m: 2.0, start_m: 24.0, count: 1}
