"""Road blocks computed ahead (Simulation.prefetch_road, realtime mode's executor thread).

Truth: the same simulation stepped without any prefetch, bit for bit, for the quarter car
on the ISO road and the FE corner; and a prefetched block is the one the step takes (the
step then computes no road at all).
"""
import numpy as np
import pytest

from suspension_sim.plant_factory import make_simulation
from suspension_sim.scenario import Scenario, load_scenario


def stepped(scenario, n, prefetch_every):
    sim = make_simulation(scenario)
    out = []
    for k in range(n):
        if prefetch_every and k % prefetch_every == 0:
            sim.prefetch_road()
        sim.advance(0.5 + 0.5 * np.sin(k * 0.01))
        out.append(sim.values.copy())
    return np.array(out)


@pytest.mark.parametrize("name", ["mr_test2_iso_d", "wishbone_fe_bump"])
def test_prefetched_road_blocks_change_nothing(name):
    sc = load_scenario(name)
    sc = Scenario.from_params({**sc.to_params(), "duration_s": 2.5 * 1024 * sc.control_period_s})
    n = sc.n_steps
    plain = stepped(sc, n, 0)
    for every in (1, 100, 1023):
        assert np.array_equal(stepped(sc, n, every), plain), every


def test_the_step_takes_the_prefetched_block_instead_of_computing_one():
    sim = make_simulation(Scenario.from_params({**load_scenario("mr_test1_bump").to_params(), "duration_s": 3.0}))
    for _ in range(1000):
        sim.advance(1.0)
    sim.prefetch_road()
    computed = []
    sim._road_block = lambda first: computed.append(first)     # any road computed from here on
    for _ in range(100):
        sim.advance(1.0)
    assert computed == [] and sim.step_index == 1100
