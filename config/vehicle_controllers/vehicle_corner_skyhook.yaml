# Per-corner continuous Skyhook: config/controllers/continuous_skyhook.yaml at each corner, each on its
# own strut-top body accelerometer and deflection sensor (four body accelerometers).
vehicle_controller:
  ros__parameters:
    strategy: corner
    corner_strategy: continuous_skyhook
    control_period_s: 0.001
    i_min_a: 0.0
    i_max_a: 2.5
    failsafe_current_a: 1.25
    integrator_cutoff_hz: 0.1  # as the quarter-car presets
    ecu:
      plant_preset: sedan_mr   # the vehicle_sedan corner
    continuous_skyhook:
      zeta: 1.0                # as continuous_skyhook.yaml (critical damping of the body mode)
