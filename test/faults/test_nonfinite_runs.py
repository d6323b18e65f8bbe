"""Issue 29 item 5 (b, c): a plant state that goes non-finite stops offline runs, the batch and the metrics.

What passes the load-time ranges can still diverge in combination: the MR sedan's 1e6 N/m
end stop at a 50 ms RK4 step (omega h = sqrt(1e6 / m_red) 0.05 = 6.1 against RK4's 2 sqrt 2;
the tire's sqrt(225e3 / 80) 0.05 = 2.65 stays inside). Each stops with the NonFiniteStateError
line at the first non-finite sample, which an independent loop over the Simulation finds.
"""
import math

import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.analysis.cli import metrics_main
from suspension_sim.analysis.metrics import compute_metrics
from suspension_sim.nonfinite import NonFiniteStateError
from suspension_sim.plant import kernel
from suspension_sim.plant.batch import roads_at_speed, simulate_batch
from suspension_sim.plant.presets import load_plant_preset
from suspension_sim.plant_factory import make_simulation
from suspension_sim.road.factory import make_road
from suspension_sim.runner import Trajectory, main, run_offline
from suspension_sim.scenario import Scenario, load_scenario

#: A 50 ms control period of one RK4 step: the shipped bump scenario diverges (see the module docstring).
UNSTABLE = {"control_period_s": 0.05, "substeps": 1, "duration_s": 20.0}
#: The physics fields the batch records here (its stamps are not kernel outputs).
PHYSICS = ("z_s_m", "v_s_mps", "a_s_mps2", "z_u_m", "v_u_mps", "a_u_mps2", "z_def_m", "v_def_mps", "z_t_m",
           "spring_force_n", "damper_force_n", "tire_force_n", "chassis_force_n")


def _unstable_scenario() -> Scenario:
    return Scenario.from_params({**load_scenario("mr_test1_bump").to_params(), **UNSTABLE})


def _first_nonfinite(scenario: Scenario, current_a: float, fields=kernel.OUT_FIELDS) -> tuple[int, list[str]]:
    """The independent truth: step the Simulation by hand until a sample holds a non-finite field."""
    sim = make_simulation(scenario)
    index = [kernel.OUT[f] for f in fields]
    while sim.step_index < sim.n_steps:                  # fails, never hangs, if it stays finite
        values = sim.values[index]
        if not np.all(np.isfinite(values)):
            return sim.step_index, [f for f, v in zip(fields, values) if not math.isfinite(v)]
        sim.advance(current_a)
    pytest.fail("the unstable scenario stayed finite")


def test_run_offline_stops_at_the_first_non_finite_step_and_names_the_stiff_parameter():
    scenario = _unstable_scenario()
    step, fields = _first_nonfinite(scenario, 0.0)
    assert 0 < step < scenario.n_steps
    with pytest.raises(NonFiniteStateError) as err:
        run_offline(scenario, lambda s: 0.0)
    exc = err.value
    assert isinstance(exc, ParameterError)           # so every tool prints it as one line
    assert (exc.step, exc.fields) == (step, tuple(fields)) and exc.t_s == pytest.approx(step * 0.05, rel=1e-12)
    message = str(exc)
    assert "\n" not in message
    assert message.startswith(f"scenario {scenario.name} (plant sedan_mr): plant state went non-finite at step "
                              f"{step} (t = {step * 0.05:g} s: ")
    # the hint: the stop beyond RK4's limit with its value, the tire (2.65 < 2.83) not
    assert "end_stops.rate_n_per_m = 1e+06" in message and "tire.rate_n_per_m" not in message
    assert "substeps" in message


def test_the_offline_cli_exits_2_in_one_line_and_leaves_no_file(tmp_path, capsys):
    scenario_file = tmp_path / "unstable.yaml"
    scenario_file.write_text("simulator:\n  ros__parameters:\n    plant: sedan_mr\n    road: {type: half_sine, "
                             "start_m: 2.0}\n    control_period_s: 0.05\n    substeps: 1\n    duration_s: 20.0\n")
    step, _ = _first_nonfinite(load_scenario(scenario_file), 0.5)
    for suffix in (".npz", ".csv"):
        out = tmp_path / f"run{suffix}"
        assert main([str(scenario_file), "--current-a", "0.5", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("suspension_run_offline: error: scenario custom (plant sedan_mr): plant state went "
                              f"non-finite at step {step} ") and len(err.splitlines()) == 1
        assert sorted(p.name for p in tmp_path.iterdir()) == ["unstable.yaml"]    # no output, no scratch


def test_the_batch_raises_for_its_first_non_finite_run():
    scenario = _unstable_scenario()
    params = load_plant_preset(scenario.plant)
    road = make_road(scenario.road, scenario.speed_mps, scenario.seed)
    currents = (0.0, 2.5)
    truth = [_first_nonfinite(scenario, c, PHYSICS) for c in currents]
    with pytest.raises(NonFiniteStateError) as err:
        simulate_batch(params, roads_at_speed([road, road], scenario.speed_mps), currents, 0.05, 1,
                       scenario.n_steps, fields=PHYSICS, workers=1)
    exc = err.value
    # batch column k is the Simulation's sample k + 1: the error counts in samples, as run_offline does
    assert (exc.step, exc.fields) == (truth[0][0], tuple(truth[0][1]))
    assert exc.where == "plant sedan_mr batch run 0 (2 of 2 runs non-finite)"
    assert "end_stops.rate_n_per_m" in str(exc)


def _trajectory(n=2000, dt=1e-3):
    t = np.arange(n) * dt
    columns = {f: np.zeros(n) for f in kernel.OUT_FIELDS}
    columns.update(seq=np.arange(n), t_s=t, a_s_mps2=np.sin(2 * np.pi * 1.5 * t), wheel_contact=np.ones(n, bool),
                   end_stop_active=np.zeros(n, bool), plant=np.full(n, "sedan_mr"))
    return columns


def test_metrics_refuse_a_non_finite_sample_in_the_window_and_name_it():
    state = _trajectory()
    state["tire_force_n"][1500] = np.nan
    state["z_def_m"][1500] = np.inf
    with pytest.raises(NonFiniteStateError) as err:
        compute_metrics(state, static_load_n=4854.0, stroke_m=0.04)
    assert (err.value.step, err.value.t_s) == (1500, 1.5)
    assert set(err.value.fields) == {"z_def_m", "tire_force_n"}
    # outside the analysed window it does not matter
    state = _trajectory()
    state["tire_force_n"][100] = np.nan
    assert math.isfinite(compute_metrics(state, static_load_n=4854.0, stroke_m=0.04, t_start_s=0.5)["a_w_rms_mps2"])


def test_suspension_metrics_exits_2_on_a_blown_up_run_instead_of_printing_nan(tmp_path, capsys):
    scenario = _unstable_scenario()
    step, _ = _first_nonfinite(scenario, 0.0)
    sim = make_simulation(scenario)
    rows = []
    for _ in range(step + 20):                           # the run as a simulator node records it past the blow-up
        rows.append(sim.values.copy())
        sim.advance(0.0)
    path = tmp_path / "blown_up.npz"
    Trajectory.from_values(np.array(rows), "sedan_mr", scenario.name).save_npz(path)
    assert metrics_main([str(path)]) == 2
    out, err = capsys.readouterr()
    assert len(err.splitlines()) == 1 and f"went non-finite at step {step} " in err and "nan" not in out
