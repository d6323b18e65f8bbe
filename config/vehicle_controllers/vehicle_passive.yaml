# Vehicle passive reference: the quarter-car passive law (constant MR current) at all four corners.
# Section vehicle_controller: read by suspension_ctrl.vehicle (the quarter-car registry skips vehicle_* presets).
vehicle_controller:
  ros__parameters:
    strategy: passive
    control_period_s: 0.001
    i_min_a: 0.0              # SPEC sec. 5, as config/controllers/passive.yaml
    i_max_a: 2.5
    failsafe_current_a: 1.25  # as the quarter-car presets
    passive:
      current_a: 0.0          # the unpowered (softest) damper; the demo sweeps it for a fair reference
