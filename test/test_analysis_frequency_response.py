"""Stepped-sine frequency-response tool against the analytic 2-DOF quarter-car transfer function."""
import numpy as np
import pytest

from suspension_sim.analysis.frequency_response import FrequencyGrid, current_map, load_grid
from suspension_sim.analysis.transfer_function import quarter_car_response
from suspension_sim.params import ParameterError, config_path, load_params_file
from suspension_sim.plant.presets import load_preset
from suspension_sim.plant.quarter_car import QuarterCarParams

C_S = 3000.0
FREQS = (0.5, 1.6, 4.0, 8.4, 12.0, 20.0)


@pytest.fixture(scope="module")
def linear_sedan():
    """sedan_mr masses and rates with a linear damper, no lift-off and no end stops: the 2-DOF model."""
    d = load_params_file(config_path("presets", "sedan_mr.yaml"))
    d["damper"] = {"type": "linear", "damping_n_s_per_m": C_S}
    d["tire"]["lift_off"] = False
    d["end_stops"]["enabled"] = False
    return QuarterCarParams.from_params(d)


@pytest.fixture(scope="module")
def grid():
    # 4 s settling: the body mode (damping ratio 0.36 at 3000 N s/m) decays by e^-15.
    return FrequencyGrid(FREQS, (0.01, 0.03), (0.0, 2.5), settle_periods=1.0, settle_time_s=4.0,
                         fit_periods=1, min_fit_time_s=0.5)


def test_linear_plant_matches_analytic_transfer_function(linear_sedan, grid):
    fr = current_map(linear_sedan, grid)
    h = quarter_car_response(np.array(FREQS), 415.0, 80.0, 43.2e3, 225e3, C_S)
    for response, exact in h.items():
        sim = fr.gains[response]                 # (currents, amplitudes, frequencies)
        assert sim.shape == (2, 2, len(FREQS))
        np.testing.assert_allclose(sim, np.broadcast_to(exact, sim.shape), rtol=1e-3,
                                   err_msg=response)


def test_stepped_runs_give_the_batched_numbers():
    """The MR plant, several amplitudes and currents: same numbers at the same map indices."""
    g = FrequencyGrid((1.5, 10.0), (0.01, 0.03), (0.0, 2.5), 1.0, 0.5, 1, 0.2)
    mr = load_preset("sedan_mr")
    batched = current_map(mr, g)
    stepped = current_map(mr, g, batched=False)
    # Hard damping lowers the body-acceleration gain at the body resonance, at both amplitudes.
    a_s = np.abs(batched.gains["a_s_mps2"][:, :, 0])
    assert a_s[1, 0] < a_s[0, 0] and a_s[1, 1] < a_s[0, 1]
    for response in batched.gains:
        np.testing.assert_allclose(stepped.gains[response], batched.gains[response], rtol=1e-9)


def test_csv_has_a_row_per_point(linear_sedan, tmp_path):
    g = FrequencyGrid((2.0, 5.0), (0.01,), (0.0, 1.0), 1.0, 1.0, 1, 0.2)
    fr = current_map(linear_sedan, g)
    rows = fr.write_csv(tmp_path / "fr.csv").read_text().splitlines()
    assert rows[0].startswith("current,amplitude_m,frequency_hz,a_s_mps2_gain")
    assert len(rows) == 1 + 2 * 1 * 2
    assert abs(fr.magnitude("1 A", 0.01)["z_s_m"][0]) == pytest.approx(float(rows[3].split(",")[5]), rel=1e-5)


def test_default_grid_and_errors():
    g = load_grid()
    assert len(g.frequencies_hz) >= 60 and g.frequencies_hz[0] == pytest.approx(0.1)
    assert g.frequencies_hz[-1] == pytest.approx(20.0)
    assert g.amplitudes_m == (0.01, 0.02, 0.03)
    assert g.currents_a == (0.0, 0.5, 1.0, 1.5, 2.0, 2.5)
    with pytest.raises(ParameterError, match="f_max_hz"):
        load_grid(f_max_hz=0.05)
    with pytest.raises(ParameterError, match=r"amplitudes_m\[1\]"):
        FrequencyGrid((1.0,), (0.01, -0.02), (0.0,))


def test_feb_follows_its_bands_in_closed_loop():
    """FEB (config/controllers/feb.yaml) at steady state: hard in a hard band, soft in a soft one."""
    from suspension_ctrl.registry import load_preset as load_controller

    from suspension_sim.analysis.frequency_response import controller_map

    strategy, _, law_params = load_controller("feb")
    hard_f, soft_f = 1.2, 4.0
    bands = law_params["feb.soft_bands_hz"]
    in_soft = [any(lo <= f < hi for lo, hi in zip(bands[::2], bands[1::2])) for f in (hard_f, soft_f)]
    assert in_soft == [False, True]
    g = FrequencyGrid((hard_f, soft_f), (0.02,), (0.0, 2.5), 2.0, 2.0, 2, 0.5)
    mr = load_preset("sedan_mr")
    feb = controller_map(mr, {"feb": (strategy, law_params)}, g)
    open_loop = current_map(mr, g)
    for response in feb.gains:
        closed = np.abs(feb.gains[response][0, 0])
        assert closed[0] == pytest.approx(np.abs(open_loop.gains[response][1, 0, 0]), rel=0.03), response
        assert closed[1] == pytest.approx(np.abs(open_loop.gains[response][0, 0, 1]), rel=0.03), response
