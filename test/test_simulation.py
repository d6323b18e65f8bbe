"""Simulation contract: SuspensionState field names, timing, scenarios and their parameters."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from suspension_common.params import ParameterError, load_params_file
from suspension_sim.plant import kernel
from suspension_sim.scenario import SCENARIO_PARAMETERS, Scenario, list_scenarios, load_scenario
from suspension_sim.simulation import STATE_FIELDS, Simulation, StateSample
from suspension_sim.plant_factory import make_simulation

MSG = Path(__file__).resolve().parent.parent / "msg_defs" / "msg" / "SuspensionState.msg"


def msg_fields():
    names = []
    for line in MSG.read_text().splitlines():
        line = line.split("#")[0].strip()
        if line and "=" not in line:
            names.append(line.split()[1])
    return [n for n in names if n != "header"]


def test_sample_fields_are_the_message_fields():
    assert list(STATE_FIELDS) == msg_fields()
    sim = Simulation(load_scenario("mr_test1_bump"))
    s = sim.sample()
    assert isinstance(s, StateSample) and list(s.as_dict()) == msg_fields()
    assert s.seq == 0 and s.t_s == 0.0 and s.plant == "sedan_mr" and s.wheel_contact is True
    assert isinstance(s.seq, int) and isinstance(s.end_stop_active, bool)


def test_time_distance_and_finish():
    sc = Scenario("t", "sweeper", {"type": "flat"}, speed_mps=2.0, duration_s=0.05, control_period_s=0.002)
    sim = Simulation(sc)
    assert sim.n_steps == 25
    while not sim.finished:
        sim.advance(0.0)
    s = sim.sample()
    assert s.seq == sim.step_index == 25
    assert s.t_s == 25 * 0.002 and s.x_m == 2.0 * (25 * 0.002)
    sim.reset()
    assert sim.step_index == 0 and not sim.finished and sim.clamp_count == 0


def test_shipped_scenarios():
    assert {"mr_test1_bump", "mr_test2_iso_d", "sweeper_bump_a_5kph"} <= set(list_scenarios())
    t1 = load_scenario("mr_test1_bump")
    assert t1.plant == "sedan_mr" and t1.speed_mps == pytest.approx(20 / 3.6)
    assert t1.road["height_m"] == 0.05 and t1.road["count"] == 2
    assert load_scenario("mr_test2_iso_d").road["iso_class"] == "D"
    for name in list_scenarios():
        sc = load_scenario(name)
        assert 3.0 <= sc.duration_s <= 10.0
        make_simulation(sc).advance(1.0)


def test_bump_crossing_moves_the_body_and_settles():
    sim = Simulation(load_scenario("mr_test1_bump"))
    rows = []
    while not sim.finished:
        sim.advance(1.0)
        s = sim.sample()
        rows.append((s.t_s, s.z_r_m, s.z_s_m, s.v_s_mps))
    t, z_r, z, v = np.array(rows).T
    assert 0.02 < z.max() < 0.1 and np.all(np.isfinite(z))
    # Settles: once the wheel is off the second bump (flat road) the damped body motion dies
    # away towards the static equilibrium (z_s = 0): the peak of every 0.25 s window falls, and
    # the last 0.5 s hold under 1 % of the crossing's peaks.
    off = t > t[np.nonzero(z_r)[0][-1]]
    assert t[-1] - t[off][0] > 1.5
    windows = np.floor((t[off] - t[off][0]) / 0.25)
    peaks = [np.abs(z[off][windows == w]).max() for w in np.unique(windows)]
    assert np.all(np.diff(peaks) < 0.0), peaks
    tail = t > t[-1] - 0.5
    assert np.abs(z[tail]).max() < 0.01 * np.abs(z).max()
    assert np.abs(v[tail]).max() < 0.01 * np.abs(v).max()


def test_free_decay_comes_to_rest_exactly_without_subnormal_floats():
    # After the bump the car decays freely towards equilibrium. The kernel sets state components
    # below kernel.TINY_STATE to 0, so rest is exact and no value ever turns subnormal (< 2.2e-308),
    # on which x86 arithmetic runs 10-20x slower: without it the run crawled from about 160 s on.
    sim = Simulation(dataclasses.replace(load_scenario("mr_test1_bump"), duration_s=200.0))
    out = np.empty((sim.n_steps, kernel.N_OUT))
    for k in range(sim.n_steps):
        sim.advance(0.0)
        out[k] = sim.values
    assert not np.any((out != 0.0) & (np.abs(out) < np.finfo(float).tiny))
    motion = [kernel.OUT[f] for f in ("z_s_m", "v_s_mps", "a_s_mps2", "z_u_m", "v_u_mps", "a_u_mps2", "current_a")]
    assert np.abs(out[:, kernel.OUT["z_s_m"]]).max() > 0.01          # the bump did move the body
    assert np.all(out[-1, motion] == 0.0)


def test_from_params_dotted_and_nested_agree():
    flat = {"name": "x", "plant": "sweeper", "speed_mps": 3.0, "road.type": "half_sine", "road.height_m": 0.1}
    nested = {"name": "x", "plant": "sweeper", "speed_mps": 3.0, "road": {"type": "half_sine", "height_m": 0.1}}
    assert Scenario.from_params(flat) == Scenario.from_params(nested)
    sc = Scenario.from_params(flat)
    assert Scenario.from_params(sc.to_params()) == sc
    names = {s.name for s in SCENARIO_PARAMETERS}
    assert set(sc.to_params()) == names
    assert Scenario.from_params({**flat, "mode": "lockstep"}, ignore_unknown=True) == sc


@pytest.mark.parametrize("key, value, words", [
    ("speed_mps", -1.0, ["speed_mps", "-1.0"]),
    ("duration_s", float("nan"), ["duration_s", "nan"]),
    ("substeps", 0, ["substeps", "0"]),
    ("road.iso_class", "Z", ["road.iso_class", "'Z'", "A, B"]),
    ("road.type", "cobbles", ["road.type", "cobbles"]),
    ("colour", "red", ["unknown parameter", "colour"]),
])
def test_bad_scenario_parameters(key, value, words):
    with pytest.raises(ParameterError) as err:
        Scenario.from_params({"plant": "sedan_mr", key: value})
    for w in words:
        assert w in str(err.value)


def test_unknown_preset_or_scenario():
    with pytest.raises(ParameterError, match="bogus"):
        Simulation(Scenario("x", "bogus"))
    with pytest.raises(ParameterError, match="nope"):
        load_scenario("nope")


def test_scenario_files_are_params_files_for_the_simulator_node():
    for name in list_scenarios():
        d = load_params_file(Path(__file__).resolve().parent.parent / "config" / "scenarios" / f"{name}.yaml",
                             node="simulator")
        assert d["name"] == name
