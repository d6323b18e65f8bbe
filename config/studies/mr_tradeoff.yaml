# The MR study's question against the whole passive family: where do the seven laws
# stand on the comfort / road-holding trade-off of the sedan_mr corner?
# Passive 0-2.5 A in 11 steps; every law at its preset values, plus a small grid for
# Mix-1 (crossover 1 and 4 Hz beside the preset's 2 Hz) and FEB (band edges moved);
# ISO 8608 classes B-D at 40/60/80 km/h with 8 road seeds each (10 s runs), and MR Test 1.
#   suspension_study mr_tradeoff --out out/mr_tradeoff
study:
  ros__parameters:
    name: mr_tradeoff
    description: "MR study laws vs the passive family on sedan_mr."
    design: factorial
    controllers:
      presets: [passive, feb, mix1, skyhook, groundhook, add, sh_add]
      grids:
        mix1:
          mix1.alpha_radps: [6.283, 25.13]
        feb:
          # list-valued parameter: each level is a whole list of band edges [Hz]
          feb.soft_bands_hz: [[1.5, 7.63, 12.58, .inf], [1.85, 5.0, 12.58, .inf]]
      passive_currents_a: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5]
    plants:
      presets: [sedan_mr]
    roads:
      scenarios: [mr_test1_bump]
      iso8608:
        template: mr_test2_iso_d       # synthesis settings (1000 cosines, 5 m fade-in), 10 s
        classes: [B, C, D]
        speeds_kph: [40.0, 60.0, 80.0]
        seeds: 8
        first_seed: 1
    stress:
      component: lower_a_arm
      mode: quasi_static
    optimize:
      preset: mix1
      ranges:
        mix1.alpha_radps: [3.0, 40.0]
      weights: {a_w_rms_mps2: 1.0, tire_load_rms_ratio: 1.0}
      stroke_usage_max: 1.0
      maxiter: 6
      popsize: 4
      seed: 1
      roads:                          # a smaller population for the search: one seed per class
        iso8608: {classes: [B, C, D], speeds_kph: [60.0], seeds: 1, first_seed: 101}
