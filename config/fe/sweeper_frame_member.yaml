# Longitudinal frame rail of the street-sweeper chassis under the strut top mount.
# Plain-YAML FE model format (docs/fe.md) plus a 'component' section.
# Side view: x longitudinal, y up. The rail spans 800 mm between two welded
# cross-members (A at x = 0, B at x = 0.8 m); the diagonal strut's top mount S is
# 300 mm behind A. Section and span were not published: a 30 x 30 x 2 mm AISI 1040
# square tube is a typical light-vehicle rail for a 50 kg corner.
fe_model:
  name: sweeper_frame_member
  description: "Sweeper chassis rail, AISI 1040 square tube 30 x 30 x 2 mm, 800 mm between cross-members"
  theory: timoshenko
  mass_matrix: consistent
  materials:
    aisi_1040: {E_pa: 205.0e+9, nu: 0.28, rho_kgpm3: 7850.0}
  sections:
    rail: {type: rect_tube, b_m: 0.030, h_m: 0.030, t_m: 0.002}
  nodes:
    A: [0.0, 0.0]
    S: [0.300, 0.0]
    B: [0.800, 0.0]
  members:
    - {name: front, from: A, to: S, elements: 3, material: aisi_1040, section: rail}
    - {name: rear, from: S, to: B, elements: 5, material: aisi_1040, section: rail}
  springs:
    # Welded joints to the cross-members: near clamped. k_theta = 1e7 N m/rad is ~1300x
    # the rail's own bending stiffness E I / L = 7.5e3 N m/rad; kx = ky = 1e10 N/m is ~100x
    # its axial stiffness E A / L (9e7 N/m over the 500 mm rear span).
    - {name: cross_member_front, i: A, j: ground, kx_n_per_m: 1.0e+10, ky_n_per_m: 1.0e+10, ktheta_nm_per_rad: 1.0e+7}
    - {name: cross_member_rear, i: B, j: ground, kx_n_per_m: 1.0e+10, ky_n_per_m: 1.0e+10, ktheta_nm_per_rad: 1.0e+7}
  damping:
    modal_ratio: 0.02        # welded steel frame (SPEC)
component:
  material: aisi_1040
  loads:
    # chassis_force_n is the total vertical suspension force on the body (positive up).
    # Static: the sweeper's sprung corner mass 50 kg x 9.81 = 490.5 N.
    - name: strut_vertical
      node: S
      direction: v
      fields: [chassis_force_n]
      scale: 1.0
      static_n: 490.5
    # The strut is inclined 30 deg from vertical (SPEC default a0) in the rail's plane:
    # its horizontal component is the vertical one times tan(30 deg) = 0.5774,
    # pointing forward (-x) as the strut top leans back. Static 490.5 x 0.5774 = 283.2 N.
    - name: strut_horizontal
      node: S
      direction: u
      fields: [chassis_force_n]
      scale: -0.5774
      static_n: -283.2
  recovery_points:
    - {name: front_weld_top, member: front, at: 0.0, fibre: top}
    - {name: front_weld_bottom, member: front, at: 0.0, fibre: bottom}
    - {name: mount_top, member: front, at: 1.0, fibre: top}
    - {name: mount_bottom, member: front, at: 1.0, fibre: bottom}
    - {name: rear_weld_top, member: rear, at: 1.0, fibre: top}
