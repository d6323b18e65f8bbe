"""MR damper: tanh law at hand-computed points, current lag, command clamping."""
import json
import math

import numba
import numpy as np
import pytest

from suspension_sim.plant import kernel, load_plant_preset
from suspension_sim.plant.dampers import CurrentLag
from suspension_sim.scenario import Scenario
from suspension_sim.simulation import Simulation

# SPEC sec. 2, typed in here independently of config/presets/sedan_mr.yaml
EXT = dict(fc=1355.30, c0=6366.46, c1=5.92, k0=0.01, k1=10.56)
COMP = dict(fc=605.63, c0=3838.21, c1=53.46, k0=-5171.11, k1=24.45)


def spec_force(x, v, u):
    s = EXT if v > 0 else COMP
    return s["c0"] * v + s["k0"] * x + u * s["fc"] * math.tanh(s["c1"] * v + s["k1"] * x)


@pytest.mark.parametrize("x, v, u", [
    (0.01, 0.1, 1.0), (0.0, 0.5, 2.5), (-0.02, 0.05, 0.3),      # extension
    (0.01, -0.1, 1.0), (0.0, -0.5, 2.5), (-0.03, -0.02, 0.0),   # compression
])
def test_mr_force_matches_formula(x, v, u):
    damper = load_plant_preset("sedan_mr").damper
    assert damper.force_n(x, v, u) == pytest.approx(spec_force(x, v, u), rel=1e-12, abs=1e-9)


def test_mr_force_one_point_by_hand():
    # extension, x = 0, v = 0.1 m/s, 1 A: 636.646 + 1355.30 tanh(0.592) = 636.646 + 1355.30 * 0.5313325...
    f = load_plant_preset("sedan_mr").damper.force_n(0.0, 0.1, 1.0)
    assert f == pytest.approx(636.646 + 1355.30 * 0.5313325, abs=1e-3)


def _sim(scenario_duration=0.2):
    return Simulation(Scenario("lag", "sedan_mr", {"type": "flat"}, duration_s=scenario_duration))


def test_current_lag_reaches_90_percent_at_39_ms():
    sim = _sim()
    current = [sim.sample().current_a]
    for _ in range(60):
        sim.advance(2.5)
        current.append(sim.sample().current_a)
    assert current[39] == pytest.approx(0.9 * 2.5, rel=1e-9)   # 39 steps of 1 ms
    assert current[38] < 0.9 * 2.5 < current[40]
    assert CurrentLag(0.039).tau_s == pytest.approx(0.039 / math.log(10.0))


def test_commands_are_clamped_and_counted_never_nan():
    sim = _sim()
    applied = []
    for cmd in (3.0, -1.0, float("nan"), float("inf"), "junk", 1.0, 2.5, 0.0):
        sim.advance(cmd)
        applied.append(sim.sample().command_a)
    assert applied == [2.5, 0.0, 0.0, 0.0, 0.0, 1.0, 2.5, 0.0]
    assert sim.clamp_count == 5
    assert all(math.isfinite(v) for v in sim.sample().as_dict().values() if isinstance(v, float))
    assert sim.checkpoint()["clamp_count"] == 5
    json.dumps(sim.checkpoint())


def test_mr_force_in_simulation_is_vertical_law_at_the_state():
    # the sample's damper force equals the law at the sample's deflection, rate and current
    sim = Simulation(Scenario("bump", "sedan_mr", {"type": "half_sine", "height_m": 0.05, "length_m": 3.5},
                              speed_mps=20 / 3.6, duration_s=1.0))
    for k in range(600):
        sim.advance(1.0 + np.sin(k / 50.0))
        s = sim.sample()
        if k % 50 == 0:
            assert s.damper_force_n == pytest.approx(spec_force(s.z_def_m, s.v_def_mps, s.current_a),
                                                     rel=1e-9, abs=1e-9)


@numba.njit
def _worst_tanh_ulp(x):
    """The largest |kernel.tanh - libm tanh| over x, in ulp of the libm value, and where."""
    worst, at = 0.0, 0.0
    for v in x:
        ref = np.tanh(v)               # scalar np.tanh in numba is the libm call
        err = abs(kernel.tanh(v) - ref) / np.spacing(abs(ref)) if ref != 0.0 else abs(kernel.tanh(v))
        if err > worst:
            worst, at = err, v
    return worst, at


#: The bound docs/plant.md and kernel.tanh state. The largest error, found in 10^9 random
#: samples, is 12 ulp, just above powers of two (where the ulp of tanh(x) < x halves), at:
TANH_MAX_ULP = 12
TANH_WORST_X = (0.03125090632175183, 0.0625404155816119, 0.12505657647342774, 0.12564972170203473,
                0.2510899090558317)


def test_kernel_tanh_is_libm_tanh_within_the_documented_ulp():
    # the kernel's own tanh (vectorisable, see kernel.tanh) against libm over the whole range,
    # densest where the error peaks: just above 2^-k
    rng = np.random.default_rng(12)
    above_powers = [2.0 ** -k * (1.0 + 0.02 * rng.random(100_000)) for k in range(1, 28)]
    x = np.concatenate([np.linspace(-25.0, 25.0, 2_000_001), np.geomspace(1e-300, 30.0, 100_001),
                        -np.geomspace(1e-300, 30.0, 100_001), *above_powers, -above_powers[2], TANH_WORST_X])
    worst, at = _worst_tanh_ulp(x)
    assert 10.0 < worst <= TANH_MAX_ULP, (worst, at)     # the documented bound is the truth, not slack
    assert kernel.tanh(0.0) == 0.0 and math.copysign(1.0, kernel.tanh(-0.0)) == -1.0
    assert kernel.tanh(40.0) == 1.0 and kernel.tanh(-math.inf) == -1.0 and math.isnan(kernel.tanh(math.nan))
