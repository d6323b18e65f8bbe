"""scripts/bootstrap.py is idempotent: a second run with nothing changed redoes nothing."""
import hashlib
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
SITE = VENV / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"
#: What bootstrap writes: step stamps, the message package, the editable install, the ROS layout.
WRITTEN = [VENV / ".bootstrap", SITE / "suspension_msgs", VENV / "lib" / "semiactive_suspension",
           VENV / "share" / "semiactive_suspension", VENV / "share" / "ament_index" / "resource_index" / "packages",
           *SITE.glob("*semiactive_suspension*")]


def snapshot() -> dict[str, tuple]:
    """Relative path -> (link target or content hash, mtime, mode) of every entry under WRITTEN,
    symlinks not followed; Python's byte-code caches are not bootstrap's.
    """
    out = {}
    for top in WRITTEN:
        entries = [top] + ([Path(d) / n for d, dirs, names in os.walk(top) for n in dirs + names]
                           if top.is_dir() and not top.is_symlink() else [])
        for path in entries:
            if "__pycache__" in path.parts:
                continue
            st = path.lstat()
            if path.is_symlink():
                what = "-> " + os.readlink(path)
            elif path.is_file():
                what = hashlib.sha256(path.read_bytes()).hexdigest()
            else:
                what = "dir"
            out[str(path.relative_to(VENV))] = (what, st.st_mtime_ns, st.st_mode)
    return out


def bootstrap() -> subprocess.CompletedProcess:
    done = subprocess.run(["python3", str(ROOT / "scripts" / "bootstrap.py")], cwd=ROOT, capture_output=True,
                          text=True, timeout=1800)
    assert done.returncode == 0, done.stdout + done.stderr
    return done


def test_second_bootstrap_changes_nothing_and_says_only_ready():
    bootstrap()                      # brings the venv up to date (what `make test` already did)
    before = snapshot()
    assert any(k.startswith(".bootstrap/") for k in before) and any("suspension_msgs" in k for k in before)
    again = bootstrap()
    assert again.stdout.splitlines() == [f"[bootstrap] ready: {VENV} (AMENT_PREFIX_PATH={VENV} for ros2 run)"], \
        again.stdout
    assert again.stderr == ""
    after = snapshot()
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    assert not changed, changed
