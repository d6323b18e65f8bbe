"""Offline runner: loop order, recorded columns, CSV/NPZ round trip."""
import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.plant.kernel import OUT_FIELDS
from suspension_sim.runner import Trajectory, run_offline
from suspension_sim.scenario import load_scenario
from suspension_sim.simulation import STATE_FIELDS, Simulation


def test_run_offline_loop_and_columns():
    sc = load_scenario("mr_test1_bump")
    seen = []

    def controller(s):
        seen.append(s.seq)
        return 0.1 * (s.seq % 30)             # 0 .. 2.9 A: the top is clamped

    tr = run_offline(sc, controller, duration_s=0.5)
    assert tr.n_samples == 501 and seen == list(range(500))
    assert tr.fields == STATE_FIELDS
    np.testing.assert_array_equal(tr["seq"], np.arange(501))
    np.testing.assert_array_equal(tr["t_s"], np.arange(501) * 1e-3)
    # command_a in sample k+1 is the (clamped) answer to sample k
    np.testing.assert_allclose(tr["command_a"][1:], np.minimum(0.1 * (np.arange(500) % 30), 2.5))
    assert tr["plant"][0] == "sedan_mr" and tr["wheel_contact"].dtype == bool
    # the same numbers as stepping the Simulation by hand
    sim = Simulation(sc)
    for _ in range(500):
        sim.advance(controller(sim.sample()))
    assert np.array_equal(sim.values, np.array([tr[f][-1] for f in OUT_FIELDS], dtype=float))
    with pytest.raises(KeyError, match="columns"):
        tr["nope"]


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_save_and_load_round_trip(tmp_path, suffix):
    tr = run_offline(load_scenario("sweeper_bump_a_5kph"), lambda s: 0.0, duration_s=0.2)
    path = tmp_path / f"run{suffix}"
    (tr.save_csv if suffix == ".csv" else tr.save_npz)(path)
    back = Trajectory.load(path)
    for f in STATE_FIELDS:
        assert np.array_equal(back[f], tr[f]), f
        assert back[f].dtype.kind == tr[f].dtype.kind, f
    bogus = tmp_path / "run.txt"
    bogus.write_text("a")
    with pytest.raises(ParameterError, match="suffix"):
        Trajectory.load(bogus)


def test_command_line_runner(tmp_path, capsys):
    from suspension_sim.runner import main
    out = tmp_path / "passive.npz"
    assert main(["sweeper_bump_a_5kph", "--current-a", "0.5", "--duration-s", "0.1", "--out", str(out)]) == 0
    tr = Trajectory.load(out)
    assert tr.n_samples == 101 and np.all(tr["command_a"][1:] == 0.5)
    capsys.readouterr()
    assert main(["no_such_scenario"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("suspension_run_offline: error:") and "no_such_scenario" in err
    assert len(err.splitlines()) == 1
