# Rigid-link equivalent of config/fe/wishbone_flexible.yaml: the links are rigid, so the
# corner reduces to the chassis node and the wheel centre. The strut at the middle of
# the lower arm acts at the wheel with motion ratio 0.5: wheel rate = 340 / 4 = 85 N/mm,
# wheel-level damping = 4000 / 4 = 1000 N s/m.
fe_model:
  name: wishbone_rigid
  description: "Double-wishbone corner, rigid links: two-mass equivalent"
  nodes:
    C: [0.0, 0.200]
    W: [0.450, 0.125]
  springs:
    - {name: wheel_rate, i: C, j: W, ky_n_per_m: 85.0e+3, cy_n_s_per_m: 1.0e+3}
    - {name: tire, i: W, j: ground, ky_n_per_m: 235.0e+3}
  masses:
    - {node: C, m_kg: 400.0}
    - {node: W, m_kg: 45.0}     # unsprung total of the flexible model
  supports:
    C: [u, theta]
    W: [u, theta]
