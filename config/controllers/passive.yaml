# Passive reference: constant MR current. 0 A is the unpowered (softest) MR damper.
controller:
  ros__parameters:
    strategy: passive
    control_period_s: 0.001
    i_min_a: 0.0            # SPEC sec. 5: soft = I_min = 0 A
    i_max_a: 2.5            # SPEC sec. 5: hard = I_max = 2.5 A (MR damper range, sec. 2)
    failsafe_current_a: 1.25  # not published: mid-range, firm enough for road holding, not harsh
    passive:
      current_a: 0.0
