"""The README's main job, shortened to one scenario and two controllers, end to end."""
import subprocess
import sys
from pathlib import Path

from suspension_sim.analysis.metrics import read_state


def test_demo_runs_through_ros_records_bags_and_matches_offline(tmp_path):
    exe = Path(sys.prefix) / "bin" / "suspension_demo"
    res = subprocess.run([str(exe), "--scenarios", "mr_test1_bump", "--controllers", "passive", "mix1",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    rows = [line for line in res.stdout.splitlines() if line.startswith("| mr_test1_bump")]
    assert len(rows) == 2 and all(line.rstrip().endswith("| yes |") for line in rows)
    (run,) = list(tmp_path.iterdir())
    assert (run / "report.md").is_file() and (run / "report.html").is_file()
    assert (run / "figures" / "time_mr_test1_bump.png").is_file()
    for label in ("passive", "mix1"):
        state = read_state(run / "bags" / f"mr_test1_bump__{label}")
        assert len(state["seq"]) == 5001 and state["seq"][-1] == 5000   # 5 s at 1 kHz, nothing lost
