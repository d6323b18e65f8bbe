"""Stress post-processor against hand beam calculations; von Mises forms; materials; loaders."""
import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.runner import Trajectory
from suspension_sim.simulation import BOOL_FIELDS, STATE_FIELDS
from suspension_sim.stress import (analyse, get_material, load_component, load_history, load_materials,
                                   von_mises_beam, von_mises_principal)
from suspension_sim.stress import history as history_module
from suspension_sim.stress.equivalent import signed_von_mises

STATIC_STRUT_N = 7848.0     # lower_a_arm.yaml: 2 x 400 kg x 9.81 m/s^2 at the mid-arm mount
ARM_LENGTH_M = 0.35


@pytest.fixture(scope="module")
def arm():
    return load_component("lower_a_arm")


def history(t, **fields):
    h = {"t_s": t, "x_m": 10.0 * t}
    h.update({k: np.broadcast_to(v, t.shape).astype(float) for k, v in fields.items()})
    return h


def arm_bending_pa(arm, strut_force_n):
    """Simply supported arm, strut load at mid-span: M = F L / 4, sigma = M c / I."""
    sec = arm.model.elements[0].section
    return strut_force_n * ARM_LENGTH_M / 4 * sec.fibre_m / sec.inertia_m4


def test_von_mises_beam_equals_principal_form():
    rng = np.random.default_rng(3)
    s, t = rng.normal(size=50) * 1e8, rng.normal(size=50) * 5e7
    r = np.sqrt((s / 2) ** 2 + t ** 2)
    assert np.allclose(von_mises_beam(s, t), von_mises_principal(s / 2 + r, 0.0, s / 2 - r))
    assert von_mises_principal(100.0, 100.0, 100.0) == 0.0          # hydrostatic: no distortion
    assert von_mises_principal(250e6, 0.0, 0.0) == pytest.approx(250e6)
    assert np.array_equal(np.sign(signed_von_mises([-3.0, 2.0, 1e-9], [0.0, 0.0, -1.0])), [-1, 1, -1])


def test_materials_have_the_spec_values():
    m = load_materials()
    assert (m["hsla"].yield_pa, m["hsla"].ultimate_pa) == (550e6, 650e6)
    ci = m["cast_iron_knuckle"]
    assert (ci.E_pa, ci.yield_pa, ci.ultimate_pa, ci.nu, ci.rho_kgpm3) == (170e9, 304e6, 502e6, 0.29, 7850.0)
    steel = m["aisi_1040"]
    assert (steel.yield_pa, steel.ultimate_pa) == (353e6, 519e6)
    assert steel.E_pa / (2 * (1 + steel.nu)) == pytest.approx(80e9, rel=0.01)   # published G
    assert m["hsla"].safety_factors(275e6) == pytest.approx((2.0, 650 / 275))
    with pytest.raises(ParameterError, match="unobtainium"):
        get_material("unobtainium")


@pytest.mark.parametrize("mode", ["quasi_static", "transient"])
def test_static_load_gives_hand_beam_stress_and_unit_dlf(arm, mode):
    t = np.arange(0.0, 0.05, 1e-3)
    r = analyse(arm, history(t, spring_force_n=0.0, damper_force_n=0.0), mode)
    j = r.point_names.index("strut_mount_bottom")
    expected = arm_bending_pa(arm, STATIC_STRUT_N)
    assert r.stresses["normal"][:, j] == pytest.approx(expected, rel=1e-4)       # tension at the bottom
    assert r.stresses["normal"][:, r.point_names.index("strut_mount_top")] == pytest.approx(-expected, rel=1e-4)
    assert r.stresses["von_mises"][:, j] == pytest.approx(expected, rel=1e-4)    # no shear at the fibre
    p = r.points[j]
    assert p.dynamic_load_factor == pytest.approx(1.0, abs=1e-9)
    assert p.safety_factor_yield == pytest.approx(550e6 / expected, rel=1e-4)
    assert p.damage == 0.0 and p.load_cycles == 0.0 and p.damage_basis == "per event" and np.isnan(p.life_km)
    # Shear at the bushing's neutral axis: the reaction F/2 through the section.
    sec = arm.model.elements[0].section
    k = r.point_names.index("inner_pivot_neutral")
    assert abs(r.static["shear"][k]) == pytest.approx(sec.shear_stress_factor * STATIC_STRUT_N / 2 / sec.area_m2,
                                                      rel=1e-4)


def test_recorded_force_adds_to_preload_through_the_lever(arm):
    t = np.arange(0.0, 1.0, 1e-3)
    wheel_force = 1500.0 * np.sin(2 * np.pi * 1.0 * t)          # spring pushes body up
    r = analyse(arm, history(t, spring_force_n=wheel_force, damper_force_n=0.0))
    j = r.point_names.index("strut_mount_bottom")
    assert r.stresses["normal"][:, j] == pytest.approx(arm_bending_pa(arm, STATIC_STRUT_N + 2 * wheel_force), rel=1e-4)
    assert r.points[j].dynamic_load_factor == pytest.approx((STATIC_STRUT_N + 3000.0) / STATIC_STRUT_N, rel=1e-4)
    assert r.distance_km == pytest.approx(0.00999)
    # One sine period over 10 m is an event: its damage is not scaled to a km. ASTM E1049 counts it
    # as three half cycles (0 -> peak, peak -> trough, trough -> 0), all above a tenth of the largest range.
    p = r.points[j]
    assert p.damage > 0 and p.load_cycles == 1.5 and p.damage_basis == "per event" and np.isnan(p.damage_per_km)


def test_damage_per_km_only_where_the_run_stands_for_a_road(arm):
    # 1 Hz load cycles at 10 m/s: 100 s (1 km, 100 cycles) is a road, its damage per km the damage / 1 km;
    # 3 Hz for 9 s (27 cycles but 90 m) and a single cycle in 100 s (1 km, 1 cycle) are events.
    def point(duration_s, cycles_s, frequency_hz=1.0):
        t = np.arange(0.0, duration_s, 1e-2)
        force = 1500.0 * np.sin(2 * np.pi * frequency_hz * t) * (t < cycles_s)
        r = analyse(arm, history(t, spring_force_n=force, damper_force_n=0.0))     # x_m = 10 t
        return r.points[r.point_names.index("strut_mount_bottom")]

    road = point(100.0, 100.0)
    assert road.damage_basis == "per km" and road.load_cycles == pytest.approx(100.0, abs=1.0)
    assert road.damage_per_km == pytest.approx(road.damage / (10.0 * 99.99 / 1e3))
    assert road.life_km == pytest.approx(1.0 / road.damage_per_km)
    short, bump = point(9.0, 9.0, 3.0), point(100.0, 1.0)
    assert short.load_cycles >= 20 and short.damage_basis == bump.damage_basis == "per event"
    assert np.isnan(short.damage_per_km) and np.isnan(bump.life_km) and bump.damage > 0


def test_transient_matches_quasi_static_for_slow_loads(arm):
    t = np.arange(0.0, 1.0, 1e-3)
    slow = history(t, spring_force_n=1500.0 * np.sin(2 * np.pi * t), damper_force_n=0.0)
    qs, tr = analyse(arm, slow, "quasi_static"), analyse(arm, slow, "transient")
    j = qs.point_names.index("strut_mount_bottom")
    assert (np.max(np.abs(tr.stresses["normal"][:, j] - qs.stresses["normal"][:, j]))
            < 2e-3 * qs.points[j].peak_von_mises_pa)


CANTILEVER = {
    "fe_model": {
        "name": "tip_mass_cantilever",
        "materials": {"steel": {"E_pa": 210e9, "nu": 0.3, "rho_kgpm3": 7850.0}},
        "sections": {"bar": {"type": "rectangle", "b_m": 0.02, "h_m": 0.04}},
        "nodes": {"root": [0.0, 0.0], "tip": [0.5, 0.0]},
        "members": [{"name": "bar", "from": "root", "to": "tip", "elements": 4, "material": "steel", "section": "bar"}],
        "masses": [{"node": "tip", "m_kg": 20.0}],
        "supports": {"root": ["u", "v", "theta"]},
    },
    "component": {
        "material": "hsla",
        "loads": [{"name": "tip", "node": "tip", "direction": "v", "fields": ["tire_force_n"], "scale": -1.0,
                   "static_n": -1000.0}],
        "recovery_points": [{"name": "root_top", "member": "bar", "at": 0.0, "fibre": "top"}],
    },
}


def test_sudden_step_on_a_tip_mass_doubles_the_stress_rise(tmp_path):
    import yaml
    path = tmp_path / "cantilever.yaml"
    path.write_text(yaml.safe_dump(CANTILEVER))
    comp = load_component(path)
    # The 20 kg tip mass outweighs the 3 kg bar: one undamped mode, root moment ~ tip deflection.
    t = np.arange(0.0, 0.1, 2e-5)
    r = analyse(comp, history(t, tire_force_n=np.where(t > 0.01, 1000.0, 0.0)), "transient")
    root_static = 1000.0 * 0.5 * 0.02 / (0.02 * 0.04 ** 3 / 12)        # M c / I of the preload
    p = r.points[0]
    assert p.static_von_mises_pa == pytest.approx(root_static, rel=1e-6)
    assert p.peak_von_mises_pa - p.static_von_mises_pa == pytest.approx(2 * root_static, rel=0.03)
    assert p.dynamic_load_factor == pytest.approx(3.0, rel=0.03)
    qs = analyse(comp, history(t, tire_force_n=np.where(t > 0.01, 1000.0, 0.0)), "quasi_static")
    assert qs.points[0].dynamic_load_factor == pytest.approx(2.0, rel=1e-9)


def test_frame_member_matches_clamped_beam_with_point_load():
    frame = load_component("sweeper_frame_member")
    t = np.arange(0.0, 0.01, 1e-3)
    r = analyse(frame, history(t, chassis_force_n=0.0))
    sec = frame.model.elements[0].section
    P, H, a, b, L = 490.5, 283.2, 0.3, 0.5, 0.8
    # Clamped-clamped: end moment P a b^2 / L^2 (sagging for an upward load), axial share H b / L
    # in compression ahead of the mount. Welded joints are 1000x stiffer than the rail: within 1 %.
    bending_top = -(P * a * b ** 2 / L ** 2) * sec.fibre_m / sec.inertia_m4
    axial = -H * b / L / sec.area_m2
    assert r.static["normal"][r.point_names.index("front_weld_top")] == pytest.approx(bending_top + axial, rel=0.01)
    assert r.static["axial"][0] == pytest.approx(axial, rel=0.01)
    assert frame.material.name == "aisi_1040" and frame.model.modal_damping_ratio == 0.02


def test_history_loaders_round_trip(tmp_path, arm):
    t = np.arange(0.0, 0.1, 1e-3)
    h = history(t, spring_force_n=100 * np.sin(40 * t), damper_force_n=np.cos(30 * t))
    np.savez(tmp_path / "run.npz", **h)
    names = list(h)
    np.savetxt(tmp_path / "run.csv", np.column_stack([h[k] for k in names]), delimiter=",",
               header=",".join(names), comments="")
    for path in (tmp_path / "run.npz", tmp_path / "run.csv"):
        loaded = load_history(path)
        assert set(loaded) == set(h)
        assert np.allclose(loaded["spring_force_n"], h["spring_force_n"])
    (tmp_path / "run.txt").write_text("t_s\n0\n")
    with pytest.raises(ParameterError, match="suffix"):
        load_history(tmp_path / "run.txt")
    with pytest.raises(ParameterError, match="does not exist"):
        load_history(tmp_path / "missing.npz")


def test_bad_input_is_named(arm):
    t = np.arange(0.0, 0.1, 1e-3)
    with pytest.raises(ParameterError, match="damper_force_n"):
        analyse(arm, {"t_s": t, "spring_force_n": t})
    with pytest.raises(ParameterError, match="mode"):
        analyse(arm, history(t, spring_force_n=0.0, damper_force_n=0.0), "modal")
    with pytest.raises(ParameterError, match="t_s"):
        analyse(arm, history(t[::-1], spring_force_n=0.0, damper_force_n=0.0))
    uneven = np.r_[t[:50], t[50:] + 0.0005]
    with pytest.raises(ParameterError, match="uniformly"):
        analyse(arm, history(uneven, spring_force_n=0.0, damper_force_n=0.0), "transient")


def test_offline_runner_trajectory_files_and_objects(tmp_path, arm):
    t = np.arange(0.0, 0.2, 1e-3)
    cols = {f: np.zeros(t.size) for f in STATE_FIELDS}
    cols.update(seq=np.arange(t.size), t_s=t, plant=np.full(t.size, "wishbone"),
                spring_force_n=500.0 * np.sin(20 * t), **{f: np.zeros(t.size, bool) for f in BOOL_FIELDS})
    traj = Trajectory(cols, "test")
    traj.save_npz(tmp_path / "traj.npz")
    traj.save_csv(tmp_path / "traj.csv")
    direct = analyse(arm, traj)
    for name in ("traj.npz", "traj.csv"):
        r = analyse(arm, load_history(tmp_path / name))
        assert np.allclose(r.stresses["von_mises"], direct.stresses["von_mises"], rtol=1e-12)


def test_bag_paths_go_through_the_bag_reader(tmp_path, monkeypatch):
    calls = []

    def fake_read_bag(path, topics=None):
        calls.append((path, topics))
        return {"/suspension/state": {"t_s": np.arange(3) * 0.01, "spring_force_n": np.ones(3)}}

    monkeypatch.setattr(history_module, "read_bag", fake_read_bag)   # the reader load_history calls
    bag_dir = tmp_path / "run_bag"
    bag_dir.mkdir()
    assert np.array_equal(load_history(bag_dir)["spring_force_n"], np.ones(3))
    (tmp_path / "run.mcap").write_bytes(b"")
    load_history(tmp_path / "run.mcap")
    assert [c[1] for c in calls] == [["/suspension/state"]] * 2


def test_a_preloaded_component_is_made_once_per_load_and_scales_the_static_solution():
    """A corner's component (preload at that corner's body load) is reused per load; linear FE scales its statics.

    The influence of a unit channel force does not depend on the preload (the parent's exactly);
    the static displacements are the file's times the load ratio; the parent is left as it was.
    """
    from suspension_sim.stress import load_component
    component = load_component("lower_a_arm")
    file_load_n = component.loads[0].static_n / component.loads[0].scale
    before = component.static_forces().copy()
    heavy = component.preloaded(1.2 * file_load_n)
    assert component.preloaded(1.2 * file_load_n) is heavy and component.preloaded(file_load_n) is not heavy
    u_static, influence = heavy.unit_solutions
    assert np.array_equal(influence, component.unit_solutions[1])
    reference = 1.2 * component.unit_solutions[0]
    np.testing.assert_allclose(u_static, reference, rtol=1e-12, atol=1e-12 * np.abs(reference).max())
    assert np.array_equal(component.static_forces(), before)
