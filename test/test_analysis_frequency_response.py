"""Stepped-sine frequency-response tool against the analytic 2-DOF quarter-car transfer function."""
import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from suspension_sim.analysis.frequency_response import FrequencyGrid, current_map, load_grid
from suspension_sim.analysis.transfer_function import quarter_car_response
from suspension_common.params import ParameterError, config_path, load_params_file
from suspension_sim.plant.presets import load_plant_preset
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
    mr = load_plant_preset("sedan_mr")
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
    from suspension_ctrl.registry import load_controller_preset

    from suspension_sim.analysis.frequency_response import controller_map

    strategy, _, law_params = load_controller_preset("feb")
    hard_f, soft_f = 1.2, 4.0
    bands = law_params["feb.soft_bands_hz"]
    in_soft = [any(lo <= f < hi for lo, hi in zip(bands[::2], bands[1::2])) for f in (hard_f, soft_f)]
    assert in_soft == [False, True]
    g = FrequencyGrid((hard_f, soft_f), (0.02,), (0.0, 2.5), 2.0, 2.0, 2, 0.5)
    mr = load_plant_preset("sedan_mr")
    feb = controller_map(mr, {"feb": (strategy, law_params)}, g)
    open_loop = current_map(mr, g)
    for response in feb.gains:
        closed = np.abs(feb.gains[response][0, 0])
        assert closed[0] == pytest.approx(np.abs(open_loop.gains[response][1, 0, 0]), rel=0.03), response
        assert closed[1] == pytest.approx(np.abs(open_loop.gains[response][0, 0, 1]), rel=0.03), response


LINEAR_SEDAN_YAML = f"""/**:
  ros__parameters:
    name: linear_sedan
    sprung_mass_kg: 415.0
    unsprung_mass_kg: 80.0
    spring: {{rate_n_per_m: 43200.0}}
    damper: {{type: linear, damping_n_s_per_m: {C_S}}}
    tire: {{rate_n_per_m: 225000.0, lift_off: false}}
    end_stops: {{enabled: false, stroke_m: 0.04, rate_n_per_m: 1.0e6}}
    strut: {{angle_deg: 0.0, length_m: 0.5, motion_ratio: 1.0}}
"""
SMALL_GRID_YAML = """/**:
  ros__parameters:
    f_min_hz: 0.8
    f_max_hz: 16.0
    n_frequencies: 4
    amplitudes_m: [0.01]
    currents_a: [0.0, 2.5]
    settle_periods: 1.0
    settle_time_s: 4.0
    fit_periods: 1
    min_fit_time_s: 0.5
"""


def two_dof_response(f_hz, m_s, m_u, k_s, k_t, c_s):
    """Complex gains over z_r of (M s^2 + C s + K) x = (0, k_t) z_r, typed in from SPEC sec. 1."""
    out = {name: [] for name in ("a_s_mps2", "z_s_m", "z_def_m", "z_t_m")}
    for w in 2.0 * np.pi * np.asarray(f_hz):
        a = np.array([[-w * w * m_s + 1j * w * c_s + k_s, -(1j * w * c_s + k_s)],
                      [-(1j * w * c_s + k_s), -w * w * m_u + 1j * w * c_s + k_s + k_t]])
        z_s, z_u = np.linalg.solve(a, [0.0, k_t])
        for name, value in zip(out, (-w * w * z_s, z_s, z_s - z_u, z_u - 1.0)):
            out[name].append(value)
    return {name: np.array(v) for name, v in out.items()}


def test_freq_response_tool_end_to_end_on_a_linear_plant(tmp_path):
    """The installed tool, a small grid, a linear plant: the open-loop CSV (every current) and
    the closed-loop CSV (a controller whose current the linear damper ignores) both give the
    analytic transfer function, gain and phase; the report and its plots are written.
    """
    (tmp_path / "linear.yaml").write_text(LINEAR_SEDAN_YAML)
    (tmp_path / "grid.yaml").write_text(SMALL_GRID_YAML)
    tool = Path(sys.executable).with_name("suspension_freq_response")
    done = subprocess.run([str(tool), "--plant", str(tmp_path / "linear.yaml"), "--grid", str(tmp_path / "grid.yaml"),
                           "--controllers", "skyhook", "--out", str(tmp_path / "out"), "--no-progress"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    freqs = np.geomspace(0.8, 16.0, 4)
    exact = two_dof_response(freqs, 415.0, 80.0, 43.2e3, 225e3, C_S)
    for name, key, labels in (("current", "current", ["0 A", "2.5 A"]), ("controller", "controller", ["skyhook"])):
        rows = list(csv.DictReader((tmp_path / "out" / f"frequency_response_{name}.csv").open()))
        assert [r[key] for r in rows] == [label for label in labels for _ in freqs]
        for label in labels:
            mine = [r for r in rows if r[key] == label]
            np.testing.assert_allclose([float(r["frequency_hz"]) for r in mine], freqs, rtol=1e-5)
            for response, h in exact.items():
                gain = np.array([float(r[f"{response}_gain"]) for r in mine])
                phase = np.array([float(r[f"{response}_phase_deg"]) for r in mine])
                # the CSV keeps 6 significant digits; fit and RK4 (0.1 ms) errors are ~1e-5
                np.testing.assert_allclose(gain, np.abs(h), rtol=1e-4, err_msg=(label, response))
                wrapped = (phase - np.degrees(np.angle(h)) + 180.0) % 360.0 - 180.0
                assert np.abs(wrapped).max() < 0.005, (label, response, wrapped)
    assert {p.name for p in (tmp_path / "out" / "figures").iterdir()} == {"gain_current_10mm.png",
                                                                         "gain_controller_10mm.png"}
    assert (tmp_path / "out" / "frequency_response.md").is_file()
