"""suspension_metrics reports the timing of realtime bags from their last status, and none for lockstep ones."""
from __future__ import annotations

import numpy as np
import pytest
from suspension_msgs.msg import SimStatus, SuspensionState

from suspension_common.topics import STATE_TOPIC, STATUS_TOPIC
from suspension_sim.analysis.cli import metrics_main
from suspension_sim.analysis.run_timing import TIMING_INFO, read_run_timing
from suspension_sim.bag.writer import BagWriter
from suspension_sim.timing import STATUS_FIELDS

N_STATES = 200
#: The final timing of the run; the RUNNING status before it holds other numbers, which must not show.
FINAL = {"deadline_misses": 7, "lateness_p50_s": 4.25e-05, "lateness_p99_s": 0.000875, "lateness_max_s": 0.0123,
         "command_age_p99_s": 0.002, "command_age_max_s": 0.005}


def write_run(path, mode):
    """A bag of one finished run in ``mode``: N_STATES states, a RUNNING and a FINISHED status."""
    with BagWriter(path) as bag:
        bag.add_topic(STATE_TOPIC, SuspensionState)
        bag.add_topic(STATUS_TOPIC, SimStatus)
        t_ns = 1_000_000_000
        bag.write(STATUS_TOPIC, SimStatus(state=SimStatus.STATE_RUNNING, mode=mode, step=0, deadline_misses=1,
                                          lateness_p99_s=0.5, lateness_max_s=0.5), t_ns)
        for i in range(N_STATES):
            t_s = i * 1e-3
            bag.write(STATE_TOPIC, SuspensionState(seq=i, t_s=t_s, plant="sedan_mr", wheel_contact=True,
                                                   a_s_mps2=np.sin(40.0 * t_s), z_def_m=0.01 * np.cos(40.0 * t_s)),
                      t_ns + i * 1_000_000)
        bag.write(STATUS_TOPIC, SimStatus(state=SimStatus.STATE_FINISHED, mode=mode, step=N_STATES - 1, **FINAL),
                  t_ns + N_STATES * 1_000_000)
    return path


def test_timing_names_are_the_status_fields():
    assert set(TIMING_INFO) == set(STATUS_FIELDS) <= set(SimStatus.get_fields_and_field_types())


def test_metrics_of_a_realtime_bag_report_its_final_timing(tmp_path, capsys):
    bag = write_run(tmp_path / "rt", "realtime")
    timing = read_run_timing(bag)
    assert (timing.mode, timing.step) == ("realtime", N_STATES - 1)
    assert timing.values == pytest.approx(FINAL) and isinstance(timing.values["deadline_misses"], int)
    assert metrics_main([str(bag), "--out", str(tmp_path / "report")]) == 0
    out = capsys.readouterr().out
    printed = {line.split()[0]: float(line.split()[1]) for line in out.splitlines()
               if line.split() and line.split()[0] in TIMING_INFO}
    assert printed == pytest.approx(FINAL, rel=1e-4)    # printed with 5 significant digits
    assert f"realtime run, from its start to its last status (step {N_STATES - 1})" in out
    report = (tmp_path / "report" / "metrics.md").read_text()
    assert "Realtime timing" in report and "lateness_p99_s" in report


@pytest.mark.parametrize("mode", ["lockstep", "free"])
def test_metrics_of_a_run_without_a_schedule_say_so_and_report_no_lateness(tmp_path, capsys, mode):
    bag = write_run(tmp_path / mode, mode)
    assert read_run_timing(bag).values == {}
    assert metrics_main([str(bag), "--out", str(tmp_path / "report")]) == 0
    out = capsys.readouterr().out
    assert f"{mode} mode has no schedule" in out
    assert not any(name in out for name in TIMING_INFO)
    assert "Realtime timing" not in (tmp_path / "report" / "metrics.md").read_text()


def test_a_bag_without_status_and_a_trajectory_file_have_no_timing(tmp_path):
    with BagWriter(tmp_path / "states_only") as bag:
        bag.add_topic(STATE_TOPIC, SuspensionState)
        bag.write(STATE_TOPIC, SuspensionState(seq=0), 1)
    assert read_run_timing(tmp_path / "states_only") is None
    assert read_run_timing(tmp_path / "run.npz") is None
