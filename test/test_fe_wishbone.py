"""The double-wishbone corner models of config/fe/ and the YAML model format."""
import numpy as np
import pytest
import yaml

from suspension_sim.fe import NewmarkStepper, load_fe_model, modal_analysis
from suspension_sim.fe.loader import resolve_model_path
from suspension_sim.fe.modal_report import main as modal_main
from suspension_common.params import ParameterError


@pytest.fixture(scope="module")
def flexible():
    return load_fe_model("wishbone_flexible")


def test_masses_match_the_quarter_car_preset(flexible):
    assert flexible.total_mass_kg("v") == pytest.approx(445.0, abs=0.1)   # 400 sprung + 45 unsprung
    c = flexible.dof("C", "v")
    assert flexible.mass()[c, c] == pytest.approx(400.0)


def test_wheel_rate_is_a_quarter_of_the_strut_rate(flexible):
    # Chassis held, tire removed: the wheel-centre rate of a mid-arm strut is k / 4 = 85 N/mm,
    # less the small compliance of joints and links, plus the joints' torsional rates.
    flexible.fixed_dofs.add(flexible.dof("C", "v"))
    tire = [s for s in flexible.springs if s.name == "tire"]
    flexible.springs.remove(tire[0])
    try:
        u = flexible.static(flexible.load_vector([("W", "v", 1000.0)]))
        rate = 1000.0 / u[flexible.dof("W", "v")]
    finally:
        flexible.fixed_dofs.discard(flexible.dof("C", "v"))
        flexible.springs.append(tire[0])
    assert rate == pytest.approx(340e3 / 4, rel=0.02)


def test_flexible_and_rigid_link_frequencies_are_close(flexible):
    f_flex = modal_analysis(flexible, 4)
    f_rigid = modal_analysis(load_fe_model("wishbone_rigid"), 2)
    assert f_flex.frequencies_hz[:2] == pytest.approx(f_rigid.frequencies_hz, rel=0.03)
    # Independent check of the rigid model: the 2-DOF quarter car's closed-form roots.
    ms, mu, ks, kt = 400.0, 45.0, 85e3, 235e3
    a, b, c = ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt
    w2 = np.sort(np.roots([a, b, c]).real)
    assert f_rigid.frequencies_hz == pytest.approx(np.sqrt(w2) / (2 * np.pi), rel=1e-9)
    # Bounce and wheel hop carry all vertical mass; the link modes above carry none of it.
    assert f_flex.effective_mass_fraction("v")[:2].sum() == pytest.approx(1.0, abs=1e-3)
    assert f_flex.frequencies_hz[2] > 5 * f_flex.frequencies_hz[1]


def test_viscoelastic_corner_starts_elastic_and_relaxes_softer():
    elastic = modal_analysis(load_fe_model("wishbone_flexible"), 8).frequencies_hz
    ve_model = load_fe_model("wishbone_viscoelastic")
    assert ve_model.elements[3].material.viscoelastic.E0_pa == pytest.approx(210e9)
    assert modal_analysis(ve_model, 8).frequencies_hz == pytest.approx(elastic, rel=1e-9)
    relaxed = modal_analysis(ve_model, 8, modulus="relaxed").frequencies_hz
    assert relaxed[:2] == pytest.approx(elastic[:2], rel=0.02)   # suspension modes: springs dominate
    assert np.all(relaxed[4:] < 0.9 * elastic[4:])                # link bending modes soften


def road_step_body_response(model, step_m=0.01, dt=2e-3, n=3000):
    """Body displacement after the road under the tire rises by step_m (tire force k_t z_r)."""
    stepper = NewmarkStepper.from_model(model, dt)
    free = list(model.free_dofs)
    f = np.zeros(len(free))
    f[free.index(model.dof("W", "v"))] = 235e3 * step_m
    return stepper.run(np.tile(f, (n, 1)))[:, free.index(model.dof("C", "v"))]


def test_road_step_flexible_follows_rigid_link_corner(flexible):
    z_flex = road_step_body_response(flexible)
    z_rigid = road_step_body_response(load_fe_model("wishbone_rigid"))
    assert z_flex[-1] == pytest.approx(0.01, rel=0.02)           # settles raised by the step
    assert z_flex.max() == pytest.approx(z_rigid.max(), rel=0.03)
    assert np.sqrt(np.mean((z_flex - z_rigid) ** 2)) < 0.03 * 0.01


def _write(tmp_path, doc, name="m.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc))
    return p


def test_model_format_errors_name_the_parameter(tmp_path):
    base = yaml.safe_load(resolve_model_path("wishbone_rigid").read_text())
    bad = {"fe_model": dict(base["fe_model"], springs=[{"name": "x", "i": "nowhere", "ky_n_per_m": 1.0}])}
    with pytest.raises(ParameterError, match="springs\\[0\\].i.*nowhere"):
        load_fe_model(_write(tmp_path, bad))
    # A misspelt key (here the old unit spelling) is refused by name, never read as a rate of 0.
    springs = [dict(s) for s in base["fe_model"]["springs"]]
    springs[0]["ky_npm"] = springs[0].pop("ky_n_per_m")
    with pytest.raises(ParameterError, match="springs\\[0\\]: unknown key 'ky_npm' \\(did you mean 'ky_n_per_m'"):
        load_fe_model(_write(tmp_path, {"fe_model": dict(base["fe_model"], springs=springs)}))
    bad = {"fe_model": dict(base["fe_model"], masses=[{"node": "C", "m_kg": -3}])}
    with pytest.raises(ParameterError, match="m_kg"):
        load_fe_model(_write(tmp_path, bad))
    with pytest.raises(ParameterError, match="fe_model"):
        load_fe_model(_write(tmp_path, {"model": {}}))
    with pytest.raises(ParameterError, match="allowed: .*wishbone_flexible"):
        load_fe_model("no_such_model")
    loop = _write(tmp_path, {"fe_model": {"base": str(tmp_path / "loop.yaml")}}, "loop.yaml")
    with pytest.raises(ParameterError, match="loops"):
        load_fe_model(loop)


def test_modal_report_compares_flexible_and_rigid(tmp_path, capsys):
    assert modal_main(["wishbone_flexible", "--compare", "wishbone_rigid", "--modes", "4", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "wishbone_flexible_modal.md").read_text()
    assert "Comparison with wishbone_rigid" in text and "eff. mass v" in text
    assert (tmp_path / "wishbone_flexible_modes.png").stat().st_size > 10_000
    assert modal_main(["no_such_model", "--out", str(tmp_path)]) == 2
    assert "no_such_model" in capsys.readouterr().err
