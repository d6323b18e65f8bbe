# Mid-size sedan on four MR corners: the 7-DOF vehicle of docs/vehicle.md. Every corner is the
# MR study's corner (config/presets/sedan_mr.yaml: spring, MR damper and its coil lag, tire,
# stops, unsprung mass); the body values below are not in the study: each has its source or reason.
/**:
  ros__parameters:
    name: vehicle_sedan
    body:
      mass_kg: 1660.0                # 4 x 415 kg: each corner carries the sedan_mr sprung mass
      cg_to_front_axle_m: 1.4        # mid-wheelbase, so every corner is loaded as sedan_mr (a front-engined
                                     # sedan is nearer 58:42; move the CG forward for that, e.g. 1.18 m)
      wheelbase_m: 2.8               # mid-size sedan (VW Passat B8 2.79 m, Toyota Camry XV70 2.83 m)
      track_front_m: 1.55            # same class (Passat B8 1.58 / 1.57 m)
      track_rear_m: 1.55
      cg_height_m: 0.55              # passenger cars 0.50-0.60 m (Heydinger et al., SAE 1999-01-1336)
      pitch_inertia_kg_m2: 3250.0    # m a b x dynamic index 1.0 (cars 0.9-1.1; Gillespie, Fundamentals
                                     # of Vehicle Dynamics, ch. 5): 1660 x 1.4 x 1.4 = 3254
      roll_inertia_kg_m2: 600.0      # I_xx / m = 0.36 m^2 (sedans 0.3-0.45 m^2, Heydinger et al.)
    anti_roll_bars:
      # rate at one wheel with the other held. Chosen for a roll gradient of 4.7 deg/g with the
      # tires (passenger cars 3-7 deg/g, Milliken & Milliken RCVD ch. 18) and 54 % of the roll
      # stiffness at the front (mild understeer); docs/vehicle.md gives the arithmetic
      front_n_per_m: 10000.0
      rear_n_per_m: 4000.0
    geometry:
      # link geometry (docs/vehicle.md, "Link geometry"): 0 on this car, every load transfer through
      # the springs, which the demo's and the README's numbers and the vehicle tests are written for.
      # Typical road-car values, for a variant: roll centres 0.03-0.10 m front (MacPherson, double
      # wishbone) and 0.05-0.30 m rear (Milliken & Milliken, RCVD ch. 17); anti-dive, anti-lift and
      # anti-squat 0.1-0.5 (Gillespie, Fundamentals of Vehicle Dynamics, ch. 7)
      roll_centre_front_m: 0.0
      roll_centre_rear_m: 0.0
      anti_dive_front: 0.0           # braking: fraction of the front axle's load transfer the links carry
      anti_lift_rear: 0.0            # braking, rear
      anti_lift_front: 0.0           # accelerating, front (a front-driven car)
      anti_squat_rear: 0.0           # accelerating, rear (a rear-driven car)
    corners:
      # a quarter-car preset per axle (mirrored left/right), constant rate or spring table
      # (docs/vehicle.md, "Springs at the corners")
      front: sedan_mr
      rear: sedan_mr
