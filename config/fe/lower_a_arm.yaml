# Lower control arm (A-arm) of the double-wishbone corner as a stress component.
# Plain-YAML FE model format (docs/fe.md) plus a 'component' section for the stress
# post-processor. Front view, same geometry and section as the lower arm of
# config/fe/wishbone_flexible.yaml: x lateral from the inner pivot, y up.
#
# Load path: the strut pushes the arm down at its middle (LM); the arm is carried by
# the inner bushing (LI, to the chassis) and the ball joint (LO, to the carrier and
# tire). Both supports are the joint rates of the corner model, so the arm is a
# simply supported beam: M = F L / 4 under the strut, hand-checkable.
fe_model:
  name: lower_a_arm
  description: "Lower A-arm, HSLA rectangular tube 60 x 40 x 3 mm, 350 mm pivot to ball joint"
  theory: timoshenko
  mass_matrix: consistent
  materials:
    hsla: {E_pa: 210.0e+9, nu: 0.3, rho_kgpm3: 7830.0}
  sections:
    arm: {type: rect_tube, b_m: 0.040, h_m: 0.060, t_m: 0.003}
  nodes:
    LI: [0.0, 0.0]
    LM: [0.175, 0.0]
    LO: [0.350, 0.0]
  members:
    - {name: inner, from: LI, to: LM, elements: 4, material: hsla, section: arm}
    - {name: outer, from: LM, to: LO, elements: 4, material: hsla, section: arm}
  springs:
    # Bushing and ball joint rates as in the corner model (17.544 kN/mm, 19.737 N m/rad).
    - {name: inner_bushing, i: LI, j: ground, kx_n_per_m: 17.544e+6, ky_n_per_m: 17.544e+6, ktheta_nm_per_rad: 19.737}
    - {name: ball_joint, i: LO, j: ground, ky_n_per_m: 17.544e+6, ktheta_nm_per_rad: 19.737}
  damping:
    modal_ratio: 0.0075      # as the corner model's links
component:
  material: hsla             # config/materials.yaml
  loads:
    # Recorded spring + damper forces act on the body at wheel level (positive up).
    # Motion ratio 0.5: the strut carries twice that, and pushes the arm down.
    # Static: the 400 kg corner weight at wheel level, 3924 N, doubled: 7848 N.
    - name: strut
      node: LM
      direction: v
      fields: [spring_force_n, damper_force_n]
      scale: -2.0
      static_n: -7848.0
  recovery_points:
    - {name: strut_mount_bottom, member: inner, at: 1.0, fibre: bottom}   # peak bending, tension
    - {name: strut_mount_top, member: inner, at: 1.0, fibre: top}         # peak bending, compression
    - {name: inner_quarter_bottom, member: inner, at: 0.5, fibre: bottom}
    - {name: inner_pivot_neutral, member: inner, at: 0.0, fibre: neutral} # shear at the bushing
