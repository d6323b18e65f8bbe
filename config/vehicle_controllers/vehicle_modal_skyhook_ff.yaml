# Modal Skyhook with the load-transfer feed-forward, on three body accelerometers (FL, FR, RL strut tops) and four deflection sensors:
# heave, pitch and roll damped to the sky separately (docs/vehicle.md, "Vehicle-level laws").
vehicle_controller:
  ros__parameters:
    strategy: modal_skyhook
    control_period_s: 0.001
    i_min_a: 0.0
    i_max_a: 2.5
    failsafe_current_a: 1.25
    integrator_cutoff_hz: 0.1      # as the quarter-car presets
    ecu:
      plant_preset: sedan_mr       # the corners' damper model (force -> current)
    vehicle:                       # config/vehicles/vehicle_sedan.yaml
      body_mass_kg: 1660.0
      cg_height_m: 0.55
      cg_to_front_axle_m: 1.4
      wheelbase_m: 2.8
      track_front_m: 1.55
      track_rear_m: 1.55
      roll_stiffness_front_share: 0.5419102636062447   # 59.3 of 109.4 kN m/rad at the front (docs/vehicle.md; what
                                         # suspension_sim.vehicle.ecu_calibration gives for vehicle_sedan)
      # the link geometry (the vehicle's section geometry; vehicle_sedan: none): the links' share of
      # the load transfer is left out of the feed-forward
      roll_centre_front_m: 0.0
      roll_centre_rear_m: 0.0
      anti_dive_front: 0.0
      anti_lift_rear: 0.0
      anti_lift_front: 0.0
      anti_squat_rear: 0.0
      accelerometer_x_m: [1.4, 1.4, -1.4]
      accelerometer_y_m: [0.775, -0.775, 0.775]
    modal_skyhook:
      # not tuned: the per-corner Skyhook at zeta 1 (8468 N s/m per corner) seen as modes
      # (4 c, c sum x^2, c sum y^2), so the two differ only by how the body velocity is known
      heave_n_s_per_m: 33900.0
      pitch_n_m_s_per_rad: 66400.0
      # roll: twice that equivalent (2 x 20300): roll has no comfort cost at these levels and
      # the cornering scenario's transients are roll
      roll_n_m_s_per_rad: 40600.0
      feedforward_gain: 1.0        # each corner asks its whole predicted load change as damper force
