"""The FE double-wishbone corner as a stepping plant (FESimulation).

Truth: with near-rigid links and joints it must behave as the rigid-link quarter car
(config/presets/wishbone.yaml through the RK4 Simulation); undamped and linear, Newmark's
average-acceleration rule conserves the mechanical energy exactly; the static stress at
the strut mount follows from hand statics of the lower arm; checkpoints continue
bit-identically; bad presets fail naming the parameter.
"""
import math

import numpy as np
import pytest
import yaml

from suspension_common.errors import CheckpointError
from suspension_common.params import ParameterError, config_path, load_params_file
from suspension_sim.fe_simulation import FESimulation
from suspension_sim.plant.presets import load_plant_preset
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario, load_scenario
from suspension_sim.simulation import Simulation
from suspension_sim.plant_factory import make_simulation

BUMP = {"type": "half_sine", "height_m": 0.05, "length_m": 3.5, "start_m": 1.0, "count": 1}
PRESET = load_params_file(config_path("presets", "wishbone_fe.yaml"))


def write_preset(tmp_path, name="custom_fe", **changes):
    d = {**PRESET, "name": name, **changes}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": d}}))
    return str(path)


def write_model(tmp_path, doc):
    path = tmp_path / f"{doc['fe_model']['name']}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def scenario(plant, duration_s=1.5, substeps=2, road=BUMP):
    return Scenario("fe_test", plant, dict(road), speed_mps=20 / 3.6, duration_s=duration_s, substeps=substeps)


def test_factory_picks_the_plant_and_the_shipped_scenarios_run():
    assert type(make_simulation(load_scenario("mr_test1_bump"))) is Simulation
    assert make_simulation(load_scenario("mr_test1_bump")).stresses() is None
    for name in ("wishbone_fe_bump", "wishbone_fe_iso_d"):
        sim = make_simulation(load_scenario(name))
        assert isinstance(sim, FESimulation) and sim.params.name == "wishbone_fe"
        sim.advance(1.0)
        assert sim.sample().seq == 1 and sim.sample().plant == "wishbone_fe"
    with pytest.raises(ParameterError, match="FE corner"):
        FESimulation(load_scenario("mr_test1_bump"))


@pytest.mark.parametrize("current_a", [0.5, 2.5])
def test_near_rigid_links_match_the_rigid_link_quarter_car(tmp_path, current_a):
    """Links and joints 1000x stiffer and massless, all unsprung mass (45 kg) at the wheel
    centre and no structural damping: the FE corner is then the quarter car of
    wishbone.yaml (motion ratio 0.5). Both carry the same MR damper over a 50 mm bump.
    """
    model = write_model(tmp_path, {"fe_model": {
        "base": "wishbone_flexible", "name": "wishbone_near_rigid",
        "materials": {"link": {"E_pa": 210e12, "rho_kgpm3": 0.0}, "axle": {"E_pa": 1050e12, "rho_kgpm3": 0.0},
                      "chassis": {"E_pa": 1050e12}},
        "springs": [{"name": n, "i": i, "j": j, "kx_n_per_m": 17.544e9, "ky_n_per_m": 17.544e9}
                    for n, i, j in (("li", "LIc", "LI"), ("ui", "UIc", "UI"), ("lo", "LO", "LOc"), ("uo", "UO", "UOc"))]
        + [{"name": "strut", "i": "LM", "j": "ST", "axial_n_per_m": 340e3},
           {"name": "tire", "i": "W", "j": "ground", "ky_n_per_m": 235e3}],
        "masses": [{"node": "C", "m_kg": 400.0}, {"node": "W", "m_kg": 45.0}],
        "damping": {}}})
    fe = run_offline(scenario(write_preset(tmp_path, model=model, damping={"type": "none"})), lambda s: current_a)
    qc = run_offline(scenario("wishbone", substeps=10), lambda s: current_a)
    assert fe["seq"].tolist() == qc["seq"].tolist()
    # Stated tolerance (Newmark h = 0.5 ms against RK4 h = 0.1 ms, the residual link
    # compliance): 0.1 % of the peak for motions and the spring and tire forces. The MR
    # law jumps at zero strut velocity (extension and compression sets differ in their
    # k0 x and fc tanh(k1 x) terms), and the two integrators cross zero a hair apart, so
    # damper force and body acceleration get 5 % of the peak pointwise and 1 % in RMS.
    for field in ("z_s_m", "z_u_m", "z_def_m", "v_s_mps", "spring_force_n", "tire_force_n"):
        assert np.max(np.abs(fe[field] - qc[field])) < 1e-3 * np.max(np.abs(qc[field])), field
    for field in ("a_s_mps2", "damper_force_n", "chassis_force_n"):
        diff = fe[field] - qc[field]
        assert np.max(np.abs(diff)) < 0.05 * np.max(np.abs(qc[field])), field
        assert np.sqrt(np.mean(diff ** 2)) < 0.01 * np.sqrt(np.mean(qc[field] ** 2)), field
    assert np.array_equal(fe["wheel_contact"], qc["wheel_contact"])


def _energy_j(sim):
    """Kinetic + strain energy, with 1/2 q K_b^+ q stored in each Maxwell branch spring."""
    m = sim.model
    M, K = m.reduce(m.mass()), m.reduce(m.stiffness("relaxed"))
    branches = [np.linalg.pinv(m.reduce(Kb).toarray()) for Kb, _ in m.viscoelastic_terms()]
    n = len(m.free_dofs)
    u, v, _ = sim.fe_state()
    e = 0.5 * v @ (M @ v) + 0.5 * u @ (K @ u)
    state = sim.checkpoint()["state"]
    for b, Kinv in enumerate(branches):
        q = np.array(state[(3 + b) * n:(4 + b) * n])
        e += 0.5 * q @ Kinv @ q
    return e


@pytest.mark.parametrize("model, damping, conserved", [
    ("wishbone_flexible", {"type": "none"}, True),
    ("wishbone_flexible", {"type": "modal", "modal_ratio": 0.02}, False),
    ("wishbone_flexible", {"type": "rayleigh", "ratio": 0.02, "f1_hz": 1.0, "f2_hz": 50.0}, False),
    ("wishbone_viscoelastic", {"type": "none"}, False),
])
def test_undamped_free_vibration_keeps_its_energy(tmp_path, model, damping, conserved):
    """Passive zero-rate damper, bilateral tire, no stops: after a short bump the corner
    vibrates freely; with no damping Newmark (gamma 1/2, beta 1/4) keeps the energy to
    rounding, each damping option (modal, Rayleigh, viscoelastic links) dissipates it.
    """
    preset = write_preset(tmp_path, model=model, damping=damping, tire={"lift_off": False},
                          damper={"type": "linear", "damping_n_s_per_m": 0.0},
                          end_stops={"enabled": False, "stroke_m": 0.1, "rate_n_per_m": 0.0})
    road = {**BUMP, "height_m": 0.01, "length_m": 0.5, "start_m": 0.1}
    sim = FESimulation(scenario(preset, duration_s=1.0, road=road))
    for _ in range(200):          # bump over at x = 0.6 m, t = 0.108 s
        sim.advance(0.0)
    energies = [_energy_j(sim)]
    while not sim.finished:
        for _ in range(100):
            sim.advance(0.0)
        energies.append(_energy_j(sim))
    e = np.array(energies)
    assert e[0] > 1.0
    if conserved:
        assert np.max(np.abs(e - e[0])) < 1e-9 * e[0]
    else:
        assert np.all(np.diff(e) < 0) and e[-1] < e[0] * (1 - 5e-4)


def test_static_stress_at_the_strut_mount_matches_hand_statics():
    """At rest the lower arm is a beam pinned at the inner pivot, loaded up at the ball
    joint by the wheel load less the outboard weight (upper arm: a horizontal two-force
    link) and held by the strut at mid-arm: M = V a at the strut mount, sigma = M c / I.
    """
    sim = make_simulation(load_scenario("wishbone_fe_bump"))
    names, axial, bending, shear, vm = sim.stresses()
    m, g = sim.model, sim.params.gravity_mps2
    outboard = sum(e.material.rho_kgpm3 * e.section.area_m2 * e.length_m
                   for grp in ("carrier_lower", "carrier_upper", "axle")
                   for e in (m.elements[i] for i in m.groups[grp]))
    outboard += m.nodal_mass[m.node("W"), 1]
    V = sim.params.static_tire_load_n - outboard * g
    sec = m.elements[m.groups["lower_arm_inner"][-1]].section
    a = 0.175                                                      # LM to LO
    sigma = V * a * sec.fibre_m / sec.inertia_m4
    top, bottom = names.index("lower_arm_strut_top"), names.index("lower_arm_strut_bottom")
    assert bending[top] == pytest.approx(-sigma, rel=0.03)        # sagging: top in compression
    assert bending[bottom] == pytest.approx(sigma, rel=0.03)
    assert vm[bottom] == pytest.approx(math.hypot(axial[bottom] + bending[bottom], math.sqrt(3) * shear[bottom]))
    assert np.all(vm >= 0) and len(names) == len(PRESET["stress_points"])


def test_checkpoint_restores_bit_identically_and_commands_are_clamped():
    sc = scenario("wishbone_fe", duration_s=0.4)
    sim = FESimulation(sc)
    for k in range(150):
        sim.advance(3.0 if k == 10 else float("nan") if k == 11 else 0.5)
    assert sim.clamp_count == 2
    cp = sim.checkpoint()
    rest = []
    while not sim.finished:
        sim.advance(2.0)
        rest.append(sim.values.copy())
    other = FESimulation(sc)
    other.restore(cp)
    assert other.step_index == 150 and other.clamp_count == 2
    for row in rest:
        other.advance(2.0)
        assert np.array_equal(other.values, row)
    with pytest.raises(CheckpointError, match="checkpoint state"):
        other.restore({**cp, "state": [0.0] * 5})


def test_bad_presets_fail_naming_the_parameter(tmp_path):
    with pytest.raises(ParameterError, match="strut_spring.*'spring_x'"):
        load_plant_preset(write_preset(tmp_path, strut_spring="spring_x"))
    with pytest.raises(ParameterError, match="damping.type.*'viscous'"):
        load_plant_preset(write_preset(tmp_path, damping={"type": "viscous"}))
    with pytest.raises(ParameterError, match="modal_ratio"):
        load_plant_preset(write_preset(tmp_path, damping={"type": "modal", "modal_ratio": 2.0}))
    with pytest.raises(ParameterError, match="tire_spring 'strut' must go"):
        load_plant_preset(write_preset(tmp_path, tire_spring="strut"))
    with pytest.raises(ParameterError, match="stress_points.*member"):
        load_plant_preset(write_preset(tmp_path, stress_points=[{"name": "p", "member": "nope"}]))
    with pytest.raises(ParameterError, match="FE model.*'nope'.*wishbone_flexible"):
        load_plant_preset(write_preset(tmp_path, model="nope"))
