"""Studies fail soft: Ctrl-C, damaged chunks, a lost scheduler, runs that go non-finite, studies too big to start.

Each case ends in one line that says what happened, how many runs are saved and how to resume
(no traceback), and a resumed study ends with the rows of an undisturbed one.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from suspension_sim.study import load_results, load_study, run_study
from suspension_sim.study.execution import InProcessExecutor, execute_study
from suspension_sim.study.report import plot_fatigue

BIN = Path(sys.executable).parent


def write_study(path: Path, body: str) -> Path:
    path.write_text("study:\n  ros__parameters:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines()))
    return path


def same_rows(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert len(a) == len(b) and a["run_key"].is_unique
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_exact=True)


#: Several chunks (passive runs and a law, however the executor groups them).
SMALL = """
name: small
controllers:
  presets: [skyhook]
  passive_currents_a: [0.0, 2.5]
roads:
  iso8608: {classes: [C], speeds_kph: [60.0], seeds: 2, duration_s: 1.0}
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("small")
    study = load_study(write_study(folder / "small.yaml", SMALL))
    return study, run_study(study, folder / "reference", "inprocess", report=False, log=lambda s: None)


class CountingExecutor(InProcessExecutor):
    def __init__(self):
        self.runs = 0

    def map_unordered(self, fn, items):
        for chunk in items:
            self.runs += len(chunk)
            yield fn(chunk)


def _flip(data: bytes, offset: int) -> bytes:
    return data[:offset] + bytes([data[offset] ^ 0x10]) + data[offset + 1:]


# offsets into the file (negative: from its end, where Parquet keeps its footer), or a truncation
DAMAGE = {"flip magic": lambda b: _flip(b, 0), "flip first page": lambda b: _flip(b, 8),
          "flip middle": lambda b: _flip(b, len(b) // 2), "flip footer": lambda b: _flip(b, len(b) - 40),
          "flip footer length": lambda b: _flip(b, len(b) - 6), "flip last magic": lambda b: _flip(b, len(b) - 1),
          "truncated to half": lambda b: b[:len(b) // 2], "emptied": lambda b: b""}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_damaged_chunk_is_named_set_aside_and_recomputed(small, damage, tmp_path):
    study, reference = small
    out = tmp_path / "out"
    execute_study(study, out, InProcessExecutor(), log=lambda s: None)
    chunks = sorted((out / "chunks").glob("*.parquet"))
    assert len(chunks) >= 2
    victim = max(chunks, key=lambda p: len(pd.read_parquet(p)))       # the largest: fewer than all runs
    rows, intact = len(pd.read_parquet(victim)), victim.read_bytes()
    victim.write_bytes(DAMAGE[damage](intact))
    lines, again = [], CountingExecutor()
    table = execute_study(study, out, again, log=lines.append)
    named = [line for line in lines if victim.name in line]
    assert len(named) == 1 and "damaged" in named[0] and "recomputed" in named[0], lines
    assert (out / "chunks" / "damaged" / victim.name).read_bytes() == DAMAGE[damage](intact)
    assert victim.read_bytes() == intact             # recomputed: the same rows, the same bytes
    assert again.runs == rows < study.n_runs        # exactly its runs, nothing else
    same_rows(table, reference)
    same_rows(load_results(out), reference)


def test_a_damaged_results_table_is_refused_in_one_line_and_rebuilt(small, tmp_path):
    study, reference = small
    out = tmp_path / "out"
    execute_study(study, out, InProcessExecutor(), log=lambda s: None)
    results = out / "results.parquet"
    results.write_bytes(_flip(results.read_bytes(), len(results.read_bytes()) // 2))
    from suspension_common.params import ParameterError
    with pytest.raises(ParameterError, match="results.parquet is damaged"):
        load_results(out)
    again = CountingExecutor()
    same_rows(execute_study(study, out, again, log=lambda s: None), reference)
    assert again.runs == 0


# --- runs that go non-finite ---------------------------------------------------------------
#: A wheel of 0.12 kg (allowed: a bench-rig mass) makes RK4's damper mode unstable at the 0.1 ms substep.
NONFINITE = """
name: nonfinite
controllers:
  presets: [skyhook]
  passive_currents_a: [0.0, 2.5]
plants:
  presets: [sedan_mr]
  scale: {unsprung_mass_kg: [1.0, 0.0015]}
roads:
  scenarios: [mr_test1_bump]
"""


def test_a_run_that_goes_non_finite_is_a_failed_row_and_the_study_goes_on(tmp_path):
    study = load_study(write_study(tmp_path / "nonfinite.yaml", NONFINITE))
    nominal = load_study(write_study(tmp_path / "nominal.yaml", NONFINITE.replace("[1.0, 0.0015]", "[1.0]")))
    lines = []
    table = run_study(study, tmp_path / "out", "inprocess", log=lines.append)
    assert len(table) == study.n_runs == 6
    failed = table[table["status"] == "failed"]
    assert set(failed["plant"]) == {"sedan_mr (unsprung_mass_kg x0.0015)"} and len(failed) == 3
    assert all("went non-finite at step" in e and "\n" not in e for e in failed["error"])
    assert failed["a_w_rms_mps2"].isna().all()
    ok = table[table["status"] == "ok"].reset_index(drop=True)
    assert (ok["error"] == "").all()
    reference = run_study(nominal, tmp_path / "nominal", "inprocess", report=False, log=lambda s: None)
    columns = [c for c in reference.columns if c not in ("run_index", "plant", "scale.unsprung_mass_kg")]
    # the other runs are untouched, bit for bit (a flag column holds NaN in failed rows: object dtype there)
    same_rows(ok[columns].astype(reference[columns].dtypes.to_dict()), reference[columns])
    assert any("3 of 6 runs failed" in line for line in lines), lines
    report = (tmp_path / "out" / "report.md").read_text()
    failed_section = report.split("## Failed runs")[1].split("\n## ")[0]
    assert failed_section.count("went non-finite") == 3
    statistics = pd.read_csv(tmp_path / "out" / "statistics.csv")
    assert set(statistics["plant"]) == {"sedan_mr (unsprung_mass_kg x1)"}      # failed runs take no part


@pytest.mark.filterwarnings("error")       # matplotlib warns where it draws a log axis it cannot: no figure then
def test_fatigue_plot_with_no_loggable_value_or_inf_is_drawn(tmp_path):
    means = pd.DataFrame({"controller": ["a", "b", "c", "d"], "road_group": ["ISO C"] * 4,
                          "fatigue_damage_per_km": [1e-6, np.inf, -1.0, 0.0]})
    assert plot_fatigue(means, "arm", tmp_path / "mixed.png").stat().st_size > 0
    means["fatigue_damage_per_km"] = [np.nan, np.inf, -np.inf, 0.0]
    assert plot_fatigue(means, "arm", tmp_path / "none.png").stat().st_size > 0


# --- Ctrl-C, a lost scheduler, a study too big to start (the command line, as a user runs it) ---
def _start(argv: list[str], cwd: Path) -> subprocess.Popen:
    """The tool in its own process group, SIGINT as Python's default: as a terminal's Ctrl-C reaches it."""
    def child():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.setpgrp()
    return subprocess.Popen([str(BIN / argv[0]), *argv[1:]], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=child)


def _wait_for_chunk(proc: subprocess.Popen, chunks: Path, timeout_s: float = 300) -> None:
    deadline = time.monotonic() + timeout_s
    while not list(chunks.glob("*.parquet")):
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        assert time.monotonic() < deadline, "no chunk was written"
        time.sleep(0.05)


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err[-4000:]
    return lines[0]


LONG = """
name: long
controllers:
  presets: [skyhook, mix1, groundhook]
  passive_currents_a: [0.0, 2.5]
roads:
  iso8608: {classes: [C, D], speeds_kph: [60.0], seeds: 6, duration_s: 3.0}
"""


@pytest.mark.parametrize("scheduler", ["local", "inprocess"])
def test_ctrl_c_of_the_whole_process_group_is_one_line_with_the_resume_command(scheduler, tmp_path):
    path = write_study(tmp_path / "long.yaml", LONG)
    argv = ["suspension_study", str(path), "--out", str(tmp_path / "out"), "--scheduler", scheduler, "--quiet",
            "--no-report", "--chunk-seconds", "3"]
    proc = _start(argv, tmp_path)
    try:
        _wait_for_chunk(proc, tmp_path / "out" / "chunks")
        os.killpg(proc.pid, signal.SIGINT)          # the terminal's Ctrl-C: every process of the group
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-4000:]
    line = _one_line(err)
    assert "interrupted" in line and "runs are saved in" in line and line.endswith(
        "resume with: " + " ".join(argv)), line
    saved = int(line.split("interrupted; ")[1].split(" of ")[0])
    stored = sum(len(pd.read_parquet(p)) for p in (tmp_path / "out" / "chunks").glob("*.parquet"))
    assert 0 < saved == stored < load_study(path).n_runs


def test_lost_scheduler_is_one_line_with_the_saved_runs_and_the_resume_command(tmp_path):
    path = write_study(tmp_path / "long.yaml", LONG)
    file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(file)],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        deadline = time.monotonic() + 120
        while not file.is_file():
            assert time.monotonic() < deadline, "dask scheduler did not start"
            time.sleep(0.2)
        time.sleep(0.5)
        address = json.loads(file.read_text())["address"]
        worker = subprocess.Popen([str(BIN / "dask"), "worker", address, "--nthreads", "1", "--no-nanny",
                                   "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        argv = ["suspension_study", str(path), "--out", str(tmp_path / "out"), "--scheduler", address, "--quiet",
                "--no-report", "--chunk-seconds", "3"]
        proc = _start(argv, tmp_path)
        _wait_for_chunk(proc, tmp_path / "out" / "chunks")
        scheduler.kill()
        _, err = proc.communicate(timeout=120)
    finally:
        for p in (worker, scheduler):
            if p is not None and p.poll() is None:
                p.kill()
    assert proc.returncode == 1, err[-4000:]
    line = _one_line(err)
    assert f"the Dask scheduler at {address} was lost" in line and "runs are saved in" in line, line
    assert line.endswith("resume with: " + " ".join(argv)), line
    saved = int(line.split("was lost; ")[1].split(" of ")[0])
    stored = sum(len(pd.read_parquet(p)) for p in (tmp_path / "out" / "chunks").glob("*.parquet"))
    assert 0 < saved == stored
    study = load_study(path)
    table = run_study(study, tmp_path / "out", "inprocess", report=False, log=lambda s: None)
    assert len(table) == study.n_runs and table["run_key"].is_unique


#: 1000 constant currents x 1000 roads: a million runs.
MILLION = """
name: million
controllers:
  passive_currents_a: [{currents}]
roads:
  iso8608: {{classes: [C], speeds_kph: [60.0], seeds: 1000, duration_s: 1.0}}
""".format(currents=", ".join(f"{0.0025 * i:g}" for i in range(1000)))


def test_a_million_run_study_is_refused_without_yes_and_stops_on_ctrl_c_with_bounded_memory(tmp_path):
    path = write_study(tmp_path / "million.yaml", MILLION)
    out = tmp_path / "out"
    refused = subprocess.run([str(BIN / "suspension_study"), str(path), "--out", str(out), "--scheduler",
                              "inprocess"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2, refused.stderr[-3000:]
    line = _one_line(refused.stderr)
    assert "1000000 runs" in line and "--yes" in line and "100000" in line, line
    assert not (out / "chunks").exists()                     # refused before anything started
    argv = ["suspension_study", str(path), "--out", str(out), "--scheduler", "inprocess", "--quiet", "--yes"]
    proc = _start(argv, tmp_path)
    try:
        _wait_for_chunk(proc, out / "chunks")
        while len(list((out / "chunks").glob("*.parquet"))) < 3:      # a few seconds of running
            assert proc.poll() is None, proc.communicate()[1][-3000:]
            time.sleep(0.05)
        peak_mb = _peak_rss_mb(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-3000:]
    assert "resume with: " + " ".join(argv) in _one_line(err)
    assert "1000000 runs" in stdout and "estimated" in stdout, stdout
    # The streamed study holds one window of runs beyond the loaded study (here 260 MB loaded, 370 MB running);
    # the million RunSpecs of the whole design would add about 240 MB (measured: 610 MB).
    loaded = subprocess.run([sys.executable, "-c", "import sys; from pathlib import Path; "
                             "from suspension_sim.study import load_study; load_study(sys.argv[1]); "
                             "print(Path('/proc/self/status').read_text())", str(path)],
                            capture_output=True, text=True, timeout=300, check=True).stdout
    loaded_mb = next(int(line.split()[1]) for line in loaded.splitlines() if line.startswith("VmHWM:")) / 1024
    assert peak_mb < loaded_mb + 200, (peak_mb, loaded_mb)


def _peak_rss_mb(pid: int) -> float:
    """The process's peak resident memory so far (VmHWM) [MB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmHWM")
