# S-N curve and damage rules for suspension_sim.stress.fatigue.
# The S-N line is Basquin's S_a = A N^b, drawn through two points derived from the
# material's ultimate strength Su (the "ultimate-strength rule", Shigley / Juvinall):
#   N = 1e3 cycles: S = f_1e3 * Su
#   N = endurance_cycles: S = Se = marin_factor * endurance_ratio * Su
# endurance_ratio comes from config/materials.yaml (per material).
/**:
  ros__parameters:
    fatigue:
      f_1e3: 0.9                 # low-cycle anchor, bending, steels (Shigley)
      endurance_cycles: 1.0e+6   # knee of the S-N curve for steels
      marin_factor: 0.6          # surface (forged/hot-rolled, k_a ~ 0.7) x size (k_b ~ 0.85); not published
      mean_stress: goodman       # goodman: S_ar = S_a / (1 - S_m / Su) for S_m > 0; none: ignore mean
      below_endurance: basquin   # basquin: keep the slope below Se (conservative for variable amplitude,
                                 #   "elementary Miner"); cutoff: cycles below Se do no damage
