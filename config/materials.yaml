# Structural materials for FE stress post-processing (suspension_sim.stress.materials).
# SI units. Values marked (SPEC) are the published ones; the others were not published
# for that material and are textbook values, as noted.
/**:
  ros__parameters:
    materials:
      hsla:
        description: "HSLA steel, control arms"
        yield_pa: 550.0e+6        # (SPEC)
        ultimate_pa: 650.0e+6     # (SPEC)
        E_pa: 210.0e+9            # not published: usual for steel, as the FE links
        nu: 0.30                  # not published: steel
        rho_kgpm3: 7850.0         # not published: steel
        endurance_ratio: 0.5      # wrought steel, Su < 1400 MPa: Se' = 0.5 Su (Shigley)
      cast_iron_knuckle:
        description: "Nodular cast iron, steering knuckle"
        yield_pa: 304.0e+6        # (SPEC)
        ultimate_pa: 502.0e+6     # (SPEC)
        E_pa: 170.0e+9            # (SPEC)
        nu: 0.29                  # (SPEC)
        rho_kgpm3: 7850.0         # (SPEC)
        endurance_ratio: 0.4      # cast irons: Se' ~ 0.4 Su (lower than wrought steel)
      aisi_1040:
        description: "AISI 1040 carbon steel, chassis frame"
        yield_pa: 353.0e+6        # (SPEC)
        ultimate_pa: 519.0e+6     # (SPEC)
        E_pa: 205.0e+9            # (SPEC range 190-210 GPa) with nu = 0.28 gives G = 80 GPa (SPEC)
        nu: 0.28                  # (SPEC range 0.27-0.30)
        rho_kgpm3: 7850.0         # (SPEC)
        endurance_ratio: 0.5      # wrought steel (Shigley)
