"""Style is checked, not hoped for: ruff over the whole repository, as ament runs flake8 and pep257.

The rules (pycodestyle, pyflakes, pydocstyle with the numpy convention) and their few
ignores, each with its reason, are in ruff.toml. Beside them, the house rule that only the
ROS shell imports rclpy is checked here too.
"""
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("suspension_common", "suspension_ctrl", "suspension_sim")
#: The thin ROS shell, the only modules that may import rclpy (or the messages) when imported:
#: the nodes, their shared helpers, and the demo (it starts the nodes in-process).
SHELL = ("suspension_common.ros", "suspension_sim.ros", "suspension_sim.nodes", "suspension_ctrl.nodes",
         "suspension_sim.demo")
ROS_MODULES = ("rclpy", "suspension_msgs")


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


def test_no_docstring_example_is_skipped():
    # pytest runs the packages' examples (pytest.ini); the skip policy of conftest.py only
    # sees test/, so a skipped example would pass unnoticed: usage that cannot run is a
    # literal block (::) instead.
    skipped = [f"{path.relative_to(ROOT)}:{n}" for package in PACKAGES
               for path in sorted((ROOT / package).rglob("*.py"))
               for n, line in enumerate(path.read_text().splitlines(), 1) if "doctest: +SKIP" in line]
    assert not skipped, f"skipped docstring examples (make them run, or a literal block): {', '.join(skipped)}"


def core_modules() -> list[str]:
    """Every module of the packages outside the ROS shell, by its file."""
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            if not name.startswith(SHELL):
                names.append(name)
    return names


def test_core_modules_import_without_rclpy():
    # One fresh interpreter imports the core modules; a finder first on sys.meta_path names
    # the innermost core module on the stack when rclpy or the messages are first asked
    # for, directly or through a shell module (functions may still import them when they run).
    probe = ("import importlib, sys\n"
             f"ros, packages, shell = {ROS_MODULES!r}, {PACKAGES!r}, {SHELL!r}\n"
             "def core(frame):\n"
             "    name = frame.f_globals.get('__name__', '')\n"
             "    return name.startswith(packages) and not name.startswith(shell)\n"
             "class Spy:\n"
             "    def find_spec(self, name, path=None, target=None):\n"
             "        if name in ros:\n"
             "            frame = sys._getframe(1)\n"
             "            while frame and not core(frame):\n"
             "                frame = frame.f_back\n"
             "            print(frame.f_globals['__name__'] if frame else '?', 'imports', name)\n"
             "sys.meta_path.insert(0, Spy())\n"
             "for name in sys.argv[1:]:\n"
             "    importlib.import_module(name)\n")
    modules = core_modules()
    assert len(modules) > 50, modules   # the walk found the packages
    result = subprocess.run([sys.executable, "-c", probe, *modules], cwd=ROOT, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "", (f"core modules that import the ROS shell (only {', '.join(SHELL)} may):\n"
                                 f"{result.stdout}")


@pytest.mark.parametrize("package", PACKAGES)
def test_each_top_level_package_lists_every_module_it_holds(package):
    # __all__ of a top-level package names its modules and subpackages: a new one left out
    # would be missing from `from package import *` and from the layout's one place.
    pkg = importlib.import_module(package)
    held = sorted(m.name for m in pkgutil.iter_modules(pkg.__path__))
    assert sorted(pkg.__all__) == held
