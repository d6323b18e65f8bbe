# The flexible double-wishbone corner with viscoelastic links (Wiechert / generalised
# Maxwell): E(t) = E_inf + E_1 exp(-t / tau_1), published E_inf = 42 GPa,
# E_1 = 168 GPa, tau_1 = 1 s, so E(0) = 210 GPa as the elastic links.
fe_model:
  base: wishbone_flexible
  name: wishbone_viscoelastic
  description: "Double-wishbone corner, viscoelastic links, flexible revolute joints"
  materials:
    link:
      nu: 0.3
      rho_kgpm3: 7830.0
      viscoelastic:
        E_inf_pa: 42.0e+9
        terms:
          - {E_pa: 168.0e+9, tau_s: 1.0}
