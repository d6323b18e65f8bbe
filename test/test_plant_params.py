"""Presets, spring table, end stops, tire lift-off and rejection of bad parameters."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import linalg

from suspension_common.params import ParameterError, load_params_file
from suspension_sim.plant import (ConstantRateSpring, QuarterCarParams, TableSpring, list_plant_presets,
                                  load_plant_preset)
from suspension_sim.plant.presets import PRESET_DIR
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario
from suspension_sim.simulation import Simulation


def test_presets_carry_the_spec_numbers():
    assert {"sedan_mr", "sweeper", "wishbone"} <= set(list_plant_presets())
    sedan = load_plant_preset("sedan_mr")
    assert (sedan.sprung_mass_kg, sedan.unsprung_mass_kg) == (415.0, 80.0)
    assert sedan.spring.rate_n_per_m == 43200.0 and sedan.tire.rate_n_per_m == 225000.0
    assert sedan.end_stops.stroke_ext_m == sedan.end_stops.stroke_comp_m == 0.04
    assert sedan.current_range_a == (0.0, 2.5)
    sweeper = load_plant_preset("sweeper")
    assert sweeper.damper.damping_n_s_per_m == 3800.0 and sweeper.strut.length_m == 0.212
    assert sweeper.strut.angle_deg == 30.0
    wishbone = load_plant_preset("wishbone")
    assert wishbone.spring.rate_n_per_m * wishbone.strut.motion_ratio ** 2 == pytest.approx(85000.0)
    assert load_plant_preset(PRESET_DIR / "sweeper.yaml") == sweeper


#: SPEC sec. 1 table (typed in here), sec. 3 (sweeper strut at 30 deg) and sec. 6 (wishbone:
#: strut at mid lower arm, wheel rate k/4; masses from the FE corner): m_s, m_u [kg], strut rate,
#: tire rate [N/m], strut angle [deg], motion ratio, stroke [m], current range [A] (None: passive).
SPEC_PRESETS = {
    "sedan_mr": (415.0, 80.0, 43200.0, 225000.0, 0.0, 1.0, 0.040, (0.0, 2.5)),
    "sweeper": (50.0, 8.0, 8500.0, 120000.0, 30.0, 1.0, 0.050, None),
    "wishbone": (400.0, 45.0, 340000.0, 235000.0, 0.0, 0.5, 0.060, (0.0, 2.5)),
}


def _undamped_frequencies_hz(m_s, m_u, wheel_rate, tire_rate):
    m = np.diag([m_s, m_u])
    k = np.array([[wheel_rate, -wheel_rate], [-wheel_rate, wheel_rate + tire_rate]])
    return np.sqrt(linalg.eigh(k, m, eigvals_only=True)) / (2.0 * np.pi)


@pytest.mark.parametrize("name", sorted(SPEC_PRESETS))
def test_every_preset_is_its_file_and_the_spec(name):
    m_s, m_u, k, k_t, angle_deg, ratio, stroke, current = SPEC_PRESETS[name]
    raw = load_params_file(PRESET_DIR / f"{name}.yaml")
    p = load_plant_preset(name)
    # the parameters are the file's, and the file's are the SPEC's
    assert (p.sprung_mass_kg, p.unsprung_mass_kg) == (raw["sprung_mass_kg"], raw["unsprung_mass_kg"]) == (m_s, m_u)
    assert p.spring.rate_n_per_m == raw["spring"]["rate_n_per_m"] == k
    assert p.tire.rate_n_per_m == raw["tire"]["rate_n_per_m"] == k_t
    assert (p.strut.angle_deg, p.strut.motion_ratio) == (raw["strut"]["angle_deg"], raw["strut"]["motion_ratio"]) \
        == (angle_deg, ratio)
    assert p.end_stops.stroke_ext_m == p.end_stops.stroke_comp_m == raw["end_stops"]["stroke_m"] == stroke
    if current is not None:
        assert p.current_range_a == current == (raw["damper"]["current_min_a"], raw["damper"]["current_max_a"])
    # derived: static wheel load and, from the plant's own forces at small deflections, the wheel
    # rate (k (r cos a0)^2 at equilibrium) and tire rate, hence the undamped natural frequencies
    assert p.static_tire_load_n == pytest.approx((m_s + m_u) * 9.80665, rel=1e-12)
    dz = 1e-5
    up, down = (_at_state(name, [z, 0.0, 0.0, 0.0, 0.0]).spring_force_n for z in (dz, -dz))
    wheel_rate = (down - up) / (2.0 * dz)
    assert wheel_rate == pytest.approx(k * (ratio * math.cos(math.radians(angle_deg))) ** 2, rel=1e-6)
    tire_rate = _at_state(name, [0.0, 0.0, -dz, 0.0, 0.0]).tire_force_n / dz
    assert tire_rate == pytest.approx(k_t, rel=1e-9)
    spec_hz = _undamped_frequencies_hz(m_s, m_u, k * (ratio * math.cos(math.radians(angle_deg))) ** 2, k_t)
    np.testing.assert_allclose(_undamped_frequencies_hz(m_s, m_u, wheel_rate, tire_rate), spec_hz, rtol=1e-6)
    if name == "sedan_mr":   # SPEC sec. 7: body resonance about 1-2 Hz, wheel hop about 8-12 Hz
        assert 1.0 < spec_hz[0] < 2.0 and 8.0 < spec_hz[1] < 12.0


def test_table_spring_interpolates_and_extrapolates_linearly():
    # progressive spring: 40 N/mm up to 30 mm compression, 120 N/mm beyond
    s = TableSpring((-0.03, 0.0, 0.03, 0.05), (-1200.0, 0.0, 1200.0, 3600.0))
    assert s.force_n(0.015) == pytest.approx(600.0)
    assert s.force_n(0.04) == pytest.approx(2400.0)
    assert s.force_n(0.07) == pytest.approx(3600.0 + 120000.0 * 0.02)   # extrapolated with the end slope
    assert s.force_n(-0.05) == pytest.approx(-2000.0)
    assert ConstantRateSpring(40000.0).force_n(0.01) == pytest.approx(400.0)


def test_table_spring_drives_the_plant():
    base = load_plant_preset("sedan_mr")
    table = TableSpring((-1.0, 1.0), (-43200.0, 43200.0))
    params = dataclasses.replace(base, spring=table)
    sc = Scenario("tab", "sedan_mr", {"type": "half_sine", "height_m": 0.05, "length_m": 3.5}, duration_s=1.0)
    a = run_offline(sc, lambda s: 1.0)
    b = run_offline(sc, lambda s: 1.0, params=params)
    np.testing.assert_allclose(b["z_s_m"], a["z_s_m"], rtol=0, atol=1e-12)


def _at_state(preset, state):
    sim = Simulation(Scenario("s", preset, {"type": "flat"}))
    cp = sim.checkpoint()
    cp["state"] = state
    sim.restore(cp)
    return sim.sample()


def test_end_stops_act_beyond_the_stroke():
    inside = _at_state("sedan_mr", [0.039, 0.0, 0.0, 0.0, 0.0])
    assert not inside.end_stop_active and inside.spring_force_n == pytest.approx(-43200.0 * 0.039)
    beyond = _at_state("sedan_mr", [0.0, 0.0, 0.045, 0.0, 0.0])   # 45 mm jounce
    assert beyond.end_stop_active
    assert beyond.spring_force_n == pytest.approx(43200.0 * 0.045 + 1e6 * 0.005)


def test_tire_cannot_pull():
    lifted = _at_state("sedan_mr", [0.0, 0.0, 0.05, 0.0, 0.0])   # wheel 50 mm above the road
    static = (415.0 + 80.0) * 9.80665
    assert not lifted.wheel_contact and lifted.tire_force_n == pytest.approx(-static)
    pressed = _at_state("sedan_mr", [0.0, 0.0, -0.01, 0.0, 0.0])
    assert pressed.wheel_contact and pressed.tire_force_n == pytest.approx(2250.0)
    # a 100 mm step bump at speed throws the sweeper wheel off the road
    sc = Scenario("jump", "sweeper", {"type": "step", "height_m": 0.1, "length_m": 0.5, "start_m": 1.0},
                  speed_mps=15 / 3.6, duration_s=1.5)
    tr = run_offline(sc, lambda s: 0.0)
    assert not tr["wheel_contact"].all()
    assert tr["tire_force_n"].min() >= -load_plant_preset("sweeper").static_tire_load_n - 1e-9


def _preset_dict(name="sedan_mr"):
    return load_params_file(PRESET_DIR / f"{name}.yaml")


@pytest.mark.parametrize("path, value, words", [
    (("sprung_mass_kg",), 0.0, ["sprung_mass_kg", "0.0", "[1.0, 100000.0]"]),
    (("unsprung_mass_kg",), -3.0, ["unsprung_mass_kg", "-3.0", "[0.1, 10000.0]"]),
    (("spring", "rate_n_per_m"), -1.0, ["spring.rate_n_per_m", "-1.0", "[100.0, 10000000.0]"]),
    (("tire", "rate_n_per_m"), float("nan"), ["tire.rate_n_per_m", "nan", "finite"]),
    (("damper", "type"), "hydraulic", ["damper.type", "hydraulic", "linear, valved, mr"]),
    (("damper", "current_max_a"), -1.0, ["damper.current_max_a", "-1.0"]),
    (("damper", "extension", "fc"), float("inf"), ["damper.extension.fc", "inf"]),
    (("strut", "angle_deg"), 95.0, ["strut.angle_deg", "95.0", "[0.0, 80.0]"]),
    (("end_stops", "stroke_m"), 0.0, ["end_stops.stroke_ext_m", "0.0"]),
    (("end_stops", "type"), "hydraulic", ["end_stops.type", "hydraulic", "linear, elastomer"]),
    (("end_stops", "damping_n_s_per_m"), 500.0, ["end_stops.damping_n_s_per_m", "500.0", "type linear"]),
    (("tire", "damping_n_s_per_m"), -1.0, ["tire.damping_n_s_per_m", "-1.0", "[0.0, 10000.0]"]),
])
def test_bad_preset_values_are_rejected_with_name_value_and_rule(path, value, words):
    d = _preset_dict()
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ParameterError) as err:
        QuarterCarParams.from_params(d)
    for w in words:
        assert w in str(err.value)


def test_unknown_preset_and_missing_section():
    with pytest.raises(ParameterError, match="bogus.*sedan_mr"):
        load_plant_preset("bogus")
    d = _preset_dict()
    del d["tire"]
    with pytest.raises(ParameterError, match="'tire' is missing"):
        QuarterCarParams.from_params(d)
    with pytest.raises(ParameterError, match="strictly increasing"):
        TableSpring((0.0, 0.0, 1.0), (0.0, 1.0, 2.0))
