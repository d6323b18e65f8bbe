"""Fixed-step RK4 integrator: order of convergence and bit-identical checkpoint/resume."""
import json

import numpy as np
import pytest

from suspension_common.errors import CheckpointError
from suspension_sim.plant import QuarterCarParams
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario, load_scenario
from suspension_sim.simulation import Simulation


def final_state(substeps):
    params = QuarterCarParams.linear("lin", 415.0, 80.0, 43200.0, 1500.0, 225000.0)
    road = {"type": "harmonic", "amplitude_m": 0.02, "frequency_hz": 6.0}
    # a coarse 20 ms control period so that the substep error dominates rounding
    sc = Scenario("conv", "sedan_mr", road, speed_mps=10.0, duration_s=0.6, control_period_s=0.02,
                  substeps=substeps)
    tr = run_offline(sc, lambda s: 0.0, params=params)
    return np.array([tr["z_s_m"][-1], tr["v_s_mps"][-1], tr["z_u_m"][-1], tr["v_u_mps"][-1]])


def test_rk4_converges_with_fourth_order():
    ref = final_state(256)
    errors = [np.max(np.abs(final_state(n) - ref)) for n in (4, 8, 16)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


def _controller(s):
    return 2.5 if s.v_s_mps * s.v_def_mps > 0 else 0.0   # skyhook: exercises switching


def test_checkpoint_resume_is_bit_identical():
    sc = load_scenario("mr_test2_iso_d")
    n_total, n_split = 2600, 1500      # resume inside a different road block than the start
    whole = Simulation(sc)
    ref = []
    for _ in range(n_total):
        whole.advance(_controller(whole.sample()))
        ref.append(whole.values.copy())
        if whole.step_index == n_split:
            cp = json.loads(json.dumps(whole.checkpoint()))   # through plain JSON
    resumed = Simulation(sc)
    resumed.restore(cp)
    assert np.array_equal(resumed.values, ref[n_split - 1])
    out = []
    while resumed.step_index < n_total:
        resumed.advance(_controller(resumed.sample()))
        out.append(resumed.values.copy())
    assert np.array_equal(np.array(out), np.array(ref[n_split:]))
    assert resumed.clamp_count == whole.clamp_count


def test_restore_rejects_foreign_checkpoint():
    sim = Simulation(load_scenario("mr_test1_bump"))
    cp = sim.checkpoint()
    other = Simulation(load_scenario("sweeper_bump_a_5kph"))
    with pytest.raises(CheckpointError, match="scenario"):
        other.restore(cp)
    cp["state"] = [0.0, float("nan"), 0.0, 0.0, 0.0]
    with pytest.raises(CheckpointError, match="state"):
        sim.restore(cp)
    cp = sim.checkpoint()
    cp["step_index"], cp["state"] = -1, [0.01] + cp["state"][1:]
    before = sim.checkpoint()
    with pytest.raises(CheckpointError, match="step_index"):
        sim.restore(cp)
    assert sim.checkpoint() == before      # a refused checkpoint leaves the simulation as it was
