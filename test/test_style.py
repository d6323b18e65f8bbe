"""Style is checked, not hoped for: ruff over the whole repository, as ament runs flake8 and pep257.

The rules (pycodestyle, pyflakes, pydocstyle with the numpy convention) and their few
ignores, each with its reason, are in ruff.toml.
"""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_finds_nothing():
    # No paths: ruff checks the project it finds from ruff.toml (package, tests, bench,
    # scripts, launch files), minus its default excludes (.venv, build).
    result = subprocess.run([sys.executable, "-m", "ruff", "check", "--output-format", "concise", "--no-cache"],
                            cwd=ROOT, capture_output=True, text=True)
    if "No module named ruff" in result.stderr:
        pytest.fail("ruff is not installed in this venv; run `python3 scripts/bootstrap.py` "
                    "(it installs requirements.txt pinned by constraints.txt)", pytrace=False)
    if result.returncode != 0:
        pytest.fail(f"ruff check (config: ruff.toml) found:\n{result.stdout}{result.stderr}", pytrace=False)
