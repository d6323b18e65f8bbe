"""Force-deflection table springs: interpolation, extrapolation, and the table through the
integrators (stepped and batched), against the constant-rate spring as truth.
"""
import dataclasses

import numpy as np
import pytest

from suspension_sim.plant import kernel, load_plant_preset
from suspension_sim.plant.batch import roads_at_speed, simulate_batch
from suspension_sim.plant.springs import ConstantRateSpring, TableSpring
from suspension_sim.road import make_road
from suspension_sim.scenario import Scenario
from suspension_sim.simulation import Simulation

# progressive spring: 40 N/mm up to 30 mm of compression, 80 N/mm beyond; softer in rebound
PROGRESSIVE = TableSpring((-0.05, 0.0, 0.03, 0.06), (-1500.0, 0.0, 1200.0, 3600.0))


@pytest.mark.parametrize("compression_m, force_n", [
    (0.0, 0.0), (0.015, 600.0), (0.03, 1200.0), (0.045, 2400.0),   # inside: linear between points
    (0.08, 3600.0 + 80e3 * 0.02),                                    # beyond the last point: last slope
    (-0.025, -750.0), (-0.07, -1500.0 - 30e3 * 0.02),                # rebound side, first slope
])
def test_table_interpolates_and_extrapolates_linearly(compression_m, force_n):
    assert PROGRESSIVE.force_n(compression_m) == pytest.approx(force_n, rel=1e-12, abs=1e-9)


def _table_params(spring):
    return dataclasses.replace(load_plant_preset("sedan_mr"), spring=spring)


def test_a_linear_table_behaves_as_the_constant_rate():
    k = load_plant_preset("sedan_mr").spring.rate_n_per_m
    linear_table = TableSpring((-0.2, 0.0, 0.2), (-0.2 * k, 0.0, 0.2 * k))
    sc = Scenario("bump", "sedan_mr", {"type": "half_sine", "height_m": 0.05, "length_m": 3.5},
                  speed_mps=20 / 3.6, duration_s=1.0)
    runs = []
    for params in (load_plant_preset("sedan_mr"), _table_params(linear_table)):
        sim = Simulation(sc, params)
        rows = []
        while not sim.finished:
            sim.advance(1.0)
            rows.append(sim.values.copy())
        runs.append(np.array(rows))
    assert isinstance(load_plant_preset("sedan_mr").spring, ConstantRateSpring)
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-9, atol=1e-12)
    assert np.ptp(runs[0][:, kernel.OUT["spring_force_n"]]) > 300.0       # the spring did work


def test_batched_table_spring_equals_the_stepped_run():
    params = _table_params(PROGRESSIVE)
    n, speed, currents = 1200, 10.0, [0.0, 1.0, 2.5]
    specs = [{"type": "harmonic", "amplitude_m": a, "frequency_hz": f}
             for a, f in ((0.04, 1.2), (0.02, 8.0), (0.01, 14.0))]
    roads = [make_road(s, speed) for s in specs]
    fields = ("z_s_m", "z_def_m", "spring_force_n")
    res = simulate_batch(params, roads_at_speed(roads, speed), currents, 1e-3, 10, n, fields=fields)
    for i, (spec, u) in enumerate(zip(specs, currents)):
        sim = Simulation(Scenario("h", "sedan_mr", spec, speed_mps=speed, duration_s=n * 1e-3), params)
        rows = []
        for _ in range(n):
            sim.advance(u)
            rows.append(sim.values.copy())
        rows = np.array(rows)
        for name in fields:
            assert np.array_equal(res[name][i], rows[:, kernel.OUT[name]]), name
    assert np.max(-res["z_def_m"][0]) > 0.03     # run 0 reached the stiffer part of the table
