"""FEB band derivation on the linear quarter car, whose comfort curves share an invariant point.

For the 2-DOF quarter car the body-acceleration gain does not depend on the damping at
the wheel-hop frequency sqrt(k_t / m_u) (Hedrick and Butsuen's invariant point), so a soft
and a hard damper must swap order exactly there.
"""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from suspension_sim.analysis.feb_bands import better_bands, complement, derive_feb_bands
from suspension_sim.analysis.transfer_function import quarter_car_response
from suspension_common.params import ParameterError, config_path, load_params_file

M_S, M_U, K_S, K_T = 415.0, 80.0, 43.2e3, 225e3


def test_comfort_crossing_at_invariant_point():
    f = np.geomspace(0.1, 20.0, 120)
    soft = {k: np.abs(v) for k, v in quarter_car_response(f, M_S, M_U, K_S, K_T, 800.0).items()}
    hard = {k: np.abs(v) for k, v in quarter_car_response(f, M_S, M_U, K_S, K_T, 5000.0).items()}
    bands = derive_feb_bands(f, soft, hard)
    f_wheel_hop = np.sqrt(K_T / M_U) / (2 * np.pi)
    edges = [edge for band in bands["hard_comfort"] for edge in band]
    assert min(abs(e - f_wheel_hop) for e in edges) < 0.005 * f_wheel_hop
    # Hard damping wins for comfort at the body resonance (~1.6 Hz) and loses between the modes.
    assert any(lo <= 1.6 <= hi for lo, hi in bands["hard_comfort"])
    assert any(lo <= 4.0 <= hi for lo, hi in bands["soft"])
    # soft and hard tile [f_min, f_max] without overlap.
    tiles = sorted(bands["soft"] + bands["hard"])
    assert tiles[0][0] == pytest.approx(0.1) and tiles[-1][1] == pytest.approx(20.0)
    assert all(a[1] == pytest.approx(b[0]) for a, b in zip(tiles, tiles[1:]))
    # The weight moves the balance between the single-criterion answers.
    only_comfort = derive_feb_bands(f, soft, hard, comfort_weight=1.0)
    assert only_comfort["hard"] == bands["hard_comfort"]
    only_holding = derive_feb_bands(f, soft, hard, comfort_weight=0.0)
    assert only_holding["hard"] == bands["hard_road_holding"]
    with pytest.raises(ParameterError, match="comfort_weight"):
        derive_feb_bands(f, soft, hard, comfort_weight=1.5)


def test_interval_helpers():
    assert complement([(1.0, 3.0), (5.0, 6.0)], 0.0, 10.0) == [(0.0, 1.0), (3.0, 5.0), (6.0, 10.0)]
    f = np.array([1.0, 2.0, 3.0, 4.0])
    assert better_bands(f, np.array([2.0, 2.0, 2.0, 2.0]), np.array([1.0, 1.0, 4.0, 4.0])) == [(2.5, 4.0)]
    with pytest.raises(ParameterError, match="frequency_hz"):
        better_bands(f[::-1], f, f)


@pytest.mark.slow
def test_script_reproduces_the_shipped_feb_bands():
    """scripts/derive_feb_bands.py on the default grid and sedan_mr prints the very soft bands
    config/controllers/feb.yaml ships (its comment says they come from there).
    """
    script = Path(__file__).resolve().parent.parent / "scripts" / "derive_feb_bands.py"
    done = subprocess.run([sys.executable, str(script), "--no-progress"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith("feb.soft_bands_hz: ["), last
    printed = [math.inf if v.strip() == ".inf" else float(v) for v in last.split("[")[1].rstrip("]").split(",")]
    shipped = load_params_file(config_path("controllers", "feb.yaml"))["feb"]["soft_bands_hz"]
    assert printed == [float(v) for v in shipped] and printed[-1] == math.inf
