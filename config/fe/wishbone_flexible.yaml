# Double-wishbone quarter-car corner, front view, flexible links and joints.
# Plain-YAML FE model format (docs/fe.md). SI units.
# Axes: x lateral (outboard positive), y vertical (up), origin at the lower inner pivot.
#
# Geometry (the source only drew it; chosen realistic for a mid-size car, parallel
# equal-height arms so the carrier translates at design position):
#   lower arm  LI (0, 0)      -> LO (0.350, 0)      350 mm, strut mount LM at mid-arm
#   upper arm  UI (0.050, 0.250) -> UO (0.300, 0.250)  250 mm
#   carrier    LO -> K (0.325, 0.125) -> UO             250 mm tall (ball joint to ball joint)
#   axle       K -> W (0.450, 0.125)                  wheel centre W, tire spring below it
#   strut      LM (0.175, 0) -> ST (0.175, 0.450)     vertical; motion ratio 0.5 so the
#              rigid-link wheel rate is 340 / 4 = 85 N/mm
#   chassis    node C (0, 0.200), 400 kg, vertical motion only, with near-rigid members
#              to the inner pivots and the strut top
# Each revolute joint is a pair of coincident nodes (chassis/arm or arm/carrier side)
# joined by a COMBIN7-like spring (kx, ky, k_theta).
fe_model:
  name: wishbone_flexible
  description: "Double-wishbone corner, elastic links, flexible revolute joints"
  theory: timoshenko
  mass_matrix: consistent
  materials:
    link: {E_pa: 210.0e+9, nu: 0.3, rho_kgpm3: 7830.0}
    # Chassis members: E = 1050 GPa (published, near rigid). Massless, because the whole
    # sprung mass (400 kg) is lumped at node C.
    chassis: {E_pa: 1050.0e+9, nu: 0.3, rho_kgpm3: 0.0}
    axle: {E_pa: 1050.0e+9, nu: 0.3, rho_kgpm3: 7830.0}
  sections:
    lower_arm: {type: rect_tube, b_m: 0.040, h_m: 0.060, t_m: 0.003}   # 1.55 kg over 350 mm
    upper_arm: {type: tube, d_m: 0.030, t_m: 0.003}                    # 0.50 kg over 250 mm
    carrier: {type: rectangle, b_m: 0.030, h_m: 0.050}                 # 3.00 kg (cast/forged upright)
    axle: {type: circle, d_m: 0.040}                                   # 1.23 kg stub axle
    chassis: {type: rect_tube, b_m: 0.080, h_m: 0.080, t_m: 0.004}
  nodes:
    C: [0.0, 0.200]
    LIc: [0.0, 0.0]       # chassis side of the lower inner pivot
    LI: [0.0, 0.0]        # arm side
    LM: [0.175, 0.0]      # strut mount on the lower arm
    LO: [0.350, 0.0]      # arm side of the lower ball joint
    LOc: [0.350, 0.0]     # carrier side
    UIc: [0.050, 0.250]
    UI: [0.050, 0.250]
    UO: [0.300, 0.250]
    UOc: [0.300, 0.250]
    K: [0.325, 0.125]     # carrier centre, axle root
    W: [0.450, 0.125]     # wheel centre
    ST: [0.175, 0.450]    # strut top mount (chassis)
  members:
    - {name: chassis_lower, from: C, to: LIc, material: chassis, section: chassis}
    - {name: chassis_upper, from: C, to: UIc, material: chassis, section: chassis}
    - {name: chassis_strut, from: C, to: ST, material: chassis, section: chassis}
    - {name: lower_arm_inner, from: LI, to: LM, elements: 2, material: link, section: lower_arm}
    - {name: lower_arm_outer, from: LM, to: LO, elements: 2, material: link, section: lower_arm}
    - {name: upper_arm, from: UI, to: UO, elements: 2, material: link, section: upper_arm}
    - {name: carrier_lower, from: LOc, to: K, material: link, section: carrier}
    - {name: carrier_upper, from: K, to: UOc, material: link, section: carrier}
    - {name: axle, from: K, to: W, material: axle, section: axle}
  # Joint rates, printed as 17.544, 17.544, 19.737 x 10^? in the source:
  #   kx = ky = 17.544e6 N/m (17.5 kN/mm): a stiff rubber bushing / ball joint radially;
  #     it is ~200x the wheel rate, so the joints add < 1 % compliance to the corner.
  #   k_theta = 19.737 N m/rad: a revolute joint must be nearly free in rotation. The four
  #     joints turn by z/0.35 and z/0.25 rad per metre of wheel travel, so k_theta adds
  #     2 k_theta (1/0.35^2 + 1/0.25^2) = 0.95 N/mm to the 85 N/mm wheel rate (1 %);
  #     10^3 or more would add more than the strut itself, which no real bushing does.
  springs:
    - {name: lower_inner_joint, i: LIc, j: LI, kx_n_per_m: 17.544e+6, ky_n_per_m: 17.544e+6, ktheta_nm_per_rad: 19.737}
    - {name: upper_inner_joint, i: UIc, j: UI, kx_n_per_m: 17.544e+6, ky_n_per_m: 17.544e+6, ktheta_nm_per_rad: 19.737}
    - {name: lower_ball_joint, i: LO, j: LOc, kx_n_per_m: 17.544e+6, ky_n_per_m: 17.544e+6, ktheta_nm_per_rad: 19.737}
    - {name: upper_ball_joint, i: UO, j: UOc, kx_n_per_m: 17.544e+6, ky_n_per_m: 17.544e+6, ktheta_nm_per_rad: 19.737}
    # Strut: 340 N/mm (published). Viscous constant printed as 4 x 10^?: taken as the
    # passive strut damper, 4e3 N s/m (1000 N s/m at the wheel, body damping ratio ~0.1,
    # a soft passenger-car damper; 4e2 would be nearly undamped, 4e4 locks the strut).
    - {name: strut, i: LM, j: ST, axial_n_per_m: 340.0e+3, axial_n_s_per_m: 4.0e+3}
    - {name: tire, i: W, j: ground, ky_n_per_m: 235.0e+3}       # published 235 N/mm
  masses:
    - {node: C, m_kg: 400.0}       # chassis (sprung) share of the corner, fixed by the lead
    # Wheel, tire, hub and brake lumped at the wheel centre: 45 kg unsprung in total
    # minus the links' own mass (1.55 + 0.50 + 3.00 + 1.23 = 6.28 kg).
    - {node: W, m_kg: 38.72, J_kgm2: 0.8}   # J: wheel + tire about the longitudinal axis (not published)
  supports:
    C: [u, theta]    # chassis moves vertically only
  # Modal damping factor printed as 75 x 10^-?: 75e-4 = 0.75 % of critical per mode,
  # typical of bolted steel links (0.5-2 %); 7.5 % would be far above structural
  # damping and 0.075 % below what joints and bushings alone dissipate.
  damping:
    modal_ratio: 0.0075
