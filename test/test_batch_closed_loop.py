"""Closed-loop batch: each lane's compiled law in the loop equals the same run stepped by run_offline, bit for bit."""
import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_ctrl.registry import STRATEGIES, make_controller
from suspension_sim.plant import kernel
from suspension_sim.plant.batch import STEP_BLOCK, simulate_batch
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario, load_scenario
from suspension_sim.simulation import Simulation
from suspension_sim.study import load_study
from suspension_sim.study.runs import batch_groups, batchable, run_group, run_stepped

REPO = Path(__file__).resolve().parent.parent
#: Every law at its defaults, the true-motion variants, a law whose sensor range the road leaves (its fail-safe
#: engages and releases) and one whose I_max lies above the damper's 2.5 A (the plant clamps and counts it).
LANES = ([(s, {}) for s in STRATEGIES]
         + [("skyhook", {"use_true_velocity": True}), ("mix1", {"use_true_velocity": True}),
            ("feb", {"sensor_range.a_s_mps2.max": 1.0}), ("groundhook", {"i_max_a": 4.0})])
PHYSICS = [f for f in kernel.OUT_FIELDS if f not in kernel.STAMP_FIELDS]


def offline_rows(scenario, controller):
    """Samples 1..n of run_offline's loop (sample k -> controller -> advance) and the plant's clamp count."""
    sim = Simulation(scenario)
    rows = []
    for _ in range(sim.n_steps):
        sim.advance(controller(sim.sample()))
        rows.append(sim.values.copy())
    return np.array(rows), sim.clamp_count


#: ISO D, and a 20 mm step right at the start: the sample at rest already loads the tire (a_u != 0).
SCENARIOS = [dataclasses.replace(load_scenario("mr_test2_iso_d"), duration_s=1.2),
             Scenario("step_at_start", "sedan_mr", {"type": "step", "height_m": 0.02, "start_m": 0.0},
                      speed_mps=10.0, duration_s=1.2)]


@pytest.mark.parametrize("sc", SCENARIOS, ids=lambda sc: sc.name)
def test_a_mixed_batch_equals_every_law_run_one_by_one(sc):
    """1200 periods: two road blocks of the batch, so samples and law states carry over a block's end."""
    sim = Simulation(sc)
    dt = sc.control_period_s
    out = simulate_batch(sim.params, lambda i, t: sim.road.height_m(sim.speed.distance_m(t)), None, dt, sc.substeps,
                         sc.n_steps, fields=kernel.OUT_FIELDS, workers=2,
                         controllers=[make_controller(s, p, dt) for s, p in LANES])
    assert sc.n_steps > STEP_BLOCK
    for lane, (strategy, params) in enumerate(LANES):
        rows, clamps = offline_rows(sc, make_controller(strategy, params, dt))
        for j, f in enumerate(kernel.OUT_FIELDS):
            if f in PHYSICS:
                assert np.array_equal(out[f][lane], rows[:, j]), (strategy, params, f)
        assert out["clamp_count"][lane] == clamps, (strategy, params)
    # the cases the extra lanes are there for did happen
    assert out["clamp_count"][LANES.index(("groundhook", {"i_max_a": 4.0}))] > 0
    feb = make_controller("feb", {"sensor_range.a_s_mps2.max": 1.0}, dt)
    run_offline(sc, feb)
    assert 0 < feb.invalid_input_count < sc.n_steps


def test_the_controllers_given_are_not_stepped_and_restart_from_their_packed_state():
    sc = dataclasses.replace(load_scenario("mr_test2_iso_d"), duration_s=0.3)
    sim = Simulation(sc)
    ctrl = make_controller("mix1", {}, sc.control_period_s)
    road = lambda i, t: sim.road.height_m(sim.speed.distance_m(t))     # noqa: E731
    before = ctrl.pack()
    first = simulate_batch(sim.params, road, None, sc.control_period_s, sc.substeps, sc.n_steps, controllers=[ctrl])
    assert all(np.array_equal(a, b) for a, b in zip(ctrl.pack(), before))
    again = simulate_batch(sim.params, road, None, sc.control_period_s, sc.substeps, sc.n_steps, controllers=[ctrl])
    assert all(np.array_equal(first[f], again[f]) for f in first)


def test_study_law_runs_are_batched_in_groups_of_one_kind_and_equal_the_stepped_runs():
    study = load_study("smoke")
    runs = [r for r in study.runs if r.scenario.duration_s <= 2.0]
    groups = batch_groups([r for r in runs if batchable(r)])
    assert all(len({r.controller.is_constant for r in g}) == 1 for g in groups)
    laws = next(g for g in groups if not g[0].controller.is_constant and len({r.controller.strategy for r in g}) > 1)
    for run, traj in zip(laws, run_group(laws)):
        stepped = run_stepped(run)
        for f in kernel.OUT_FIELDS:
            assert np.array_equal(traj[f], stepped[f]), (run.controller.label, f)


def test_currents_and_controllers_are_one_or_the_other():
    sc = load_scenario("mr_test1_bump")
    sim = Simulation(sc)
    road = np.zeros((1, 5, 2 * sc.substeps + 1))
    ctrl = make_controller("skyhook", {}, sc.control_period_s)
    with pytest.raises(ParameterError, match="currents_a and controllers"):
        simulate_batch(sim.params, road, [0.0], sc.control_period_s, sc.substeps, 5, controllers=[ctrl])
    with pytest.raises(ParameterError, match="controllers is empty"):
        simulate_batch(sim.params, road, None, sc.control_period_s, sc.substeps, 5, controllers=[])


def test_the_closed_loop_kernel_cache_follows_an_edit_of_the_module_it_calls(tmp_path):
    """Numba checks only a kernel's own file; kernel.jit_stamped_with also stamps the modules it calls.

    Two toy modules in a fresh folder: ``law`` (the callee) and ``loop``, whose ``stamped`` calls it
    through ``jit_stamped_with(law)`` and ``plain`` with numba's own cache=True. Each process
    prints both results and the cache hits; after ``law`` is edited, ``plain`` still serves
    the old code (the caveat is real here) and ``stamped`` the new.
    """
    (tmp_path / "law.py").write_text("from numba import njit\n\n\n@njit(cache=True)\ndef gain():\n    return 1.0\n")
    (tmp_path / "loop.py").write_text(textwrap.dedent("""\
        from numba import njit
        import law
        from suspension_sim.plant.kernel import jit_stamped_with

        @jit_stamped_with(law)
        def stamped():
            return law.gain()

        @njit(cache=True)
        def plain():
            return law.gain()
        """))
    probe = ("import loop; s, p = loop.stamped(), loop.plain(); "
             "print(s, p, sum(loop.stamped.stats.cache_hits.values()))")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(REPO)])}

    def run() -> list[str]:
        return subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True,
                              check=True).stdout.split()

    assert run() == ["1.0", "1.0", "0"]          # compiled and cached
    assert run() == ["1.0", "1.0", "1"]          # loaded from the cache
    (tmp_path / "law.py").write_text((tmp_path / "law.py").read_text().replace("1.0", "2.0"))
    assert run() == ["2.0", "1.0", "0"]          # the stamped cache missed; numba's own served stale code
