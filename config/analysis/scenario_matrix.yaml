# Default controllers x scenarios matrix of the suspension_scenario_matrix tool
# (suspension_sim.analysis.scenario_matrix).
/**:
  ros__parameters:
    # Controller presets of config/controllers (or YAML paths).
    controllers: [passive, mix1, feb, skyhook, groundhook, add, sh_add]
    # Scenarios of config/scenarios (or YAML paths): MR Test 1 (bump) and Test 2 (ISO D).
    scenarios: [mr_test1_bump, mr_test2_iso_d]
    # Generated bump family of the street-sweeper study: every bump at every speed,
    # named <name_prefix>_<bump suffix>_<speed>kph (e.g. sweeper_bump_a_5kph).
    bump_family:
      plant: sweeper
      name_prefix: sweeper_bump
      bumps: [sweeper_a, sweeper_b, sweeper_c]   # config/roads/standard_bumps.yaml
      speeds_kph: [5.0, 10.0, 15.0]
      start_m: 1.0          # flat lead-in before the bump
      # Simulated after the wheel leaves the bump. Not published: the sweeper corner
      # (body ~2 Hz, heavily damped) is at rest again well within 2 s.
      settle_s: 2.0
      control_period_s: 0.001
      substeps: 10
