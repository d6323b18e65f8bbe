"""share/semiactive_suspension/ in the venv is laid out as a colcon install: the lookups ROS
tools make (ros2launch's os.walk, ament_index, params files by path) find every file.

The lookups are re-done here as the tools do them (ros2launch is not installed):
ros2launch.api.get_share_file_path_from_package walks the package's share directory with
``os.walk`` (directory symlinks are not followed) and wants exactly one file of the name.
"""
import importlib.util
import os
import sys
from pathlib import Path

import pytest

from suspension_common.params import config_path, load_params_file

PACKAGE = "semiactive_suspension"
PREFIX = Path(sys.prefix)
ROOT = Path(__file__).resolve().parent.parent
LAUNCH_FILE = "suspension_loop.launch.py"


def load_bootstrap():
    spec = importlib.util.spec_from_file_location("bootstrap", ROOT / "scripts" / "bootstrap.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def ament_prefix(monkeypatch):
    """AMENT_PREFIX_PATH = the venv, as the README's set-up exports it."""
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(PREFIX))
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    return get_package_prefix, get_package_share_directory


def walked_files(share: Path) -> dict[Path, Path]:
    """Relative path -> path of every file os.walk sees under ``share`` (no link following)."""
    found = {}
    for top, _dirs, names in os.walk(share):
        for name in names:
            found[(Path(top) / name).relative_to(share)] = Path(top) / name
    return found


def ros2launch_lookup(share: Path, file_name: str) -> list[str]:
    """ros2launch's get_share_file_path_from_package: every match of the file name."""
    return [os.path.join(root, name) for root, _dirs, files in os.walk(share) for name in files if name == file_name]


def test_ros2_launch_by_package_finds_the_launch_file_once(ament_prefix):
    _, get_share = ament_prefix
    share = get_share(PACKAGE)
    found = ros2launch_lookup(share, LAUNCH_FILE)
    assert len(found) == 1, f"ros2 launch {PACKAGE} {LAUNCH_FILE} would find {found or 'nothing'} in {share}"
    assert os.path.isfile(found[0])  # ros2launch's is_launch_file
    assert Path(found[0]).read_bytes() == (ROOT / "launch" / LAUNCH_FILE).read_bytes()


def test_share_holds_every_data_file_in_real_directories_and_nothing_else(ament_prefix):
    _, get_share = ament_prefix
    share = Path(get_share(PACKAGE))
    linked_dirs = [Path(top) / d for top, dirs, _ in os.walk(share) for d in dirs if (Path(top) / d).is_symlink()]
    assert not linked_dirs, f"directory symlinks hide their files from os.walk: {linked_dirs}"
    expected = {Path("package.xml")} | {p.relative_to(ROOT) for folder in ("config", "launch")
                                        for p in (ROOT / folder).rglob("*")
                                        if p.is_file() and "__pycache__" not in p.parts}
    found = walked_files(share)
    assert set(found) == expected, (f"missing: {sorted(map(str, expected - set(found)))}, "
                                    f"stale: {sorted(map(str, set(found) - expected))}; run scripts/bootstrap.py")
    for rel, path in found.items():
        assert path.read_bytes() == (ROOT / rel).read_bytes(), f"{rel} differs from its source"


def test_package_prefix_and_share_directory_are_the_venv(ament_prefix):
    get_prefix, get_share = ament_prefix
    assert Path(get_prefix(PACKAGE)) == PREFIX                       # ros2 pkg prefix, ros2 run
    assert Path(get_share(PACKAGE)) == PREFIX / "share" / PACKAGE    # FindPackageShare in the launch file


def test_params_files_by_path_under_share_config(ament_prefix):
    """The launch file's default params file and the README's --params-file paths load,
    with the same content as the config the nodes read.
    """
    get_prefix, _ = ament_prefix
    config = Path(get_prefix(PACKAGE)) / "share" / PACKAGE / "config"
    loop = load_params_file(config / "loop.yaml", node="simulator")
    assert loop == load_params_file(config_path("loop.yaml"), node="simulator") and "scenario" in loop
    for name in ("recorder.yaml", "controllers/feb.yaml", "presets/sedan_mr.yaml"):
        assert (config / name).is_file(), name


def make_source(root: Path) -> None:
    for rel in ("package.xml", "config/a.yaml", "config/sub/b.yaml", "launch/x.launch.py"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(rel)


def test_lay_out_share_replaces_directory_links_removes_stale_files_and_is_idempotent(tmp_path, capsys):
    bootstrap = load_bootstrap()
    src, share = tmp_path / "src", tmp_path / "prefix" / "share" / PACKAGE
    make_source(src)
    share.mkdir(parents=True)
    for folder in ("config", "launch"):          # the old layout: one link per directory
        (share / folder).symlink_to(src / folder)
    (share / "left_over.yaml").write_text("stale")

    bootstrap.lay_out_share(share, bootstrap.share_files(src))
    assert ros2launch_lookup(share, "x.launch.py") == [str(share / "launch" / "x.launch.py")]
    assert {str(p) for p in walked_files(share)} == {"package.xml", "config/a.yaml", "config/sub/b.yaml",
                                                    "launch/x.launch.py"}
    assert not any((Path(t) / d).is_symlink() for t, dirs, _ in os.walk(share) for d in dirs)
    assert (src / "config" / "sub" / "b.yaml").read_text() == "config/sub/b.yaml"   # sources untouched

    capsys.readouterr()
    bootstrap.lay_out_share(share, bootstrap.share_files(src))
    assert capsys.readouterr().out == "", "a second run with nothing changed must change nothing"

    (src / "config" / "sub" / "b.yaml").unlink()  # a deleted source file: its link and empty folder go
    (src / "config" / "sub").rmdir()
    bootstrap.lay_out_share(share, bootstrap.share_files(src))
    assert {str(p) for p in walked_files(share)} == {"package.xml", "config/a.yaml", "launch/x.launch.py"}
    assert not (share / "config" / "sub").exists()
