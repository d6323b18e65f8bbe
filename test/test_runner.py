"""Offline runner: loop order, recorded columns, CSV/NPZ round trip, bounded memory (issue 29 item 12)."""
import re

import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.plant.kernel import OUT_FIELDS
from suspension_sim.runner import Trajectory, main, run_offline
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
    out = tmp_path / "passive.npz"
    assert main(["sweeper_bump_a_5kph", "--current-a", "0.5", "--duration-s", "0.1", "--out", str(out)]) == 0
    tr = Trajectory.load(out)
    assert tr.n_samples == 101 and np.all(tr["command_a"][1:] == 0.5)
    capsys.readouterr()
    assert main(["no_such_scenario"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("suspension_run_offline: error:") and "no_such_scenario" in err
    assert len(err.splitlines()) == 1


def _allocated_bytes(traj: Trajectory) -> int:
    """Bytes the trajectory's columns hold, each distinct buffer counted once (views share the record's)."""
    buffers = {}
    for column in traj.columns.values():
        base = column if column.base is None else column.base
        buffers[id(base)] = base.nbytes
    return sum(buffers.values())


def test_run_offline_refuses_a_trajectory_beyond_the_memory_limit_with_its_size(monkeypatch):
    from suspension_sim import record_size
    sc = load_scenario("mr_test1_bump")
    measured = _allocated_bytes(run_offline(sc, lambda s: 0.0, duration_s=1.0))
    monkeypatch.setattr(record_size, "MAX_RECORD_BYTES", measured)          # exactly enough: it runs
    assert run_offline(sc, lambda s: 0.0, duration_s=1.0).n_samples == 1001
    monkeypatch.setattr(record_size, "MAX_RECORD_BYTES", measured - 1)
    with pytest.raises(ParameterError) as err:
        run_offline(sc, lambda s: 0.0, duration_s=1.0)
    message = str(err.value)
    assert "\n" not in message and "1001 samples" in message
    assert f"needs {record_size.format_bytes(measured)} in memory" in message and "--out x.npz" in message


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_the_cli_streams_any_length_to_the_same_file(tmp_path, monkeypatch, suffix):
    from suspension_sim import record_size, runner
    sc = load_scenario("mr_test2_iso_d")
    whole = run_offline(sc, lambda s: 0.5, duration_s=2.5)
    monkeypatch.setattr(runner, "BLOCK_ROWS", 300)                         # 2501 samples: 9 blocks, a short last
    monkeypatch.setattr(record_size, "MAX_RECORD_BYTES", 1000)             # far below one in-memory trajectory
    out = tmp_path / f"run{suffix}"
    assert main(["mr_test2_iso_d", "--current-a", "0.5", "--duration-s", "2.5", "--out", str(out)]) == 0
    back = Trajectory.load(out)
    assert back.n_samples == 2501 and back.scenario == (sc.name if suffix == ".npz" else "")
    for f in STATE_FIELDS:
        assert np.array_equal(back[f], whole[f]) and back[f].dtype == whole[f].dtype, f
    if suffix == ".csv":
        whole.save_csv(tmp_path / "whole.csv")
        assert out.read_bytes() == (tmp_path / "whole.csv").read_bytes()
    expected = {out.name, "whole.csv"} if suffix == ".csv" else {out.name}
    assert {p.name for p in tmp_path.iterdir()} == expected                # no scratch left behind


def test_streaming_memory_does_not_grow_with_the_duration(tmp_path):
    import tracemalloc
    from suspension_sim.runner import stream_offline
    sc = load_scenario("mr_test1_bump")
    stream_offline(sc, lambda s: 0.0, tmp_path / "warm.npz", duration_s=0.1)      # imports, kernels, caches

    def peak_bytes(duration_s):
        tracemalloc.start()
        stream_offline(sc, lambda s: 0.0, tmp_path / "run.npz", duration_s=duration_s)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return peak

    short, long = peak_bytes(10.0), peak_bytes(30.0)    # both past the first blocks of samples and road
    more = (30001 - 10001) * 8 * len(OUT_FIELDS)        # what the 20000 more samples' float rows alone would take
    assert long < short + more / 10                     # three times the samples: the same peak, give or take


def test_the_batch_refuses_a_request_beyond_the_memory_limit_with_what_it_would_allocate(monkeypatch):
    import tracemalloc
    from suspension_sim import record_size
    from suspension_sim.plant.batch import harmonic_road, simulate_batch
    from suspension_sim.plant.presets import load_plant_preset
    args = (load_plant_preset("sedan_mr"), harmonic_road([0.01] * 4, [1.0] * 4), [0.0, 0.5, 1.0, 1.5], 1e-3, 4, 50000)
    simulate_batch(*args, fields=("z_s_m", "a_s_mps2"), workers=1)                 # kernels compiled or loaded
    tracemalloc.start()                                     # numpy reports its buffers to tracemalloc
    simulate_batch(*args, fields=("z_s_m", "a_s_mps2"), workers=1)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    monkeypatch.setattr(record_size, "MAX_RECORD_BYTES", peak // 2)
    with pytest.raises(ParameterError) as err:
        simulate_batch(*args, fields=("z_s_m", "a_s_mps2"))
    message = str(err.value)
    assert "\n" not in message and "a batch of 4 runs x 50000 steps" in message
    number, unit = re.search(r" needs ([0-9.]+) (KiB|MiB) in memory", message).groups()
    needed = float(number) * {"KiB": 2 ** 10, "MiB": 2 ** 20}[unit]
    # what a real call allocated at its peak, less the road blocks of 1000 steps that do not grow with n_steps
    assert 0.8 * peak < needed <= peak


def test_a_stream_the_disk_cannot_hold_is_refused_before_it_runs(tmp_path, monkeypatch):
    import collections
    from suspension_sim import runner
    out = tmp_path / "run.npz"
    written = runner.stream_offline(load_scenario("mr_test1_bump"), lambda s: 0.0, out, duration_s=1.0)
    size = out.stat().st_size                      # the archive of 1001 samples, as written
    out.unlink()
    usage = collections.namedtuple("usage", "total used free")
    free = int(1.5 * size)               # room for the archive, not for its column files beside it as well
    monkeypatch.setattr(runner.shutil, "disk_usage", lambda folder: usage(free, 0, free))
    with pytest.raises(ParameterError) as err:
        runner.stream_offline(load_scenario("mr_test1_bump"), lambda s: 0.0, out, duration_s=1.0)
    message = str(err.value)
    assert "\n" not in message and f"{written} samples need" in message and "on disk while written" in message
    assert not any(tmp_path.iterdir())
