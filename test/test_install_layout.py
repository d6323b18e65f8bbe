"""The venv prefix holds what `ros2 run semiactive_suspension <exe>` needs for every executable."""
import os
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import pytest
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient

from ros_fixtures import make_executor, ros_context, spin_until
from suspension_ctrl.registry import STRATEGIES


PACKAGE = "semiactive_suspension"
PREFIX = Path(sys.prefix)
ROOT = Path(__file__).resolve().parent.parent


def console_scripts():
    return {e.name: e.value for e in metadata.distribution(PACKAGE).entry_points if e.group == "console_scripts"}


def readme_executables():
    """Executables the README tells users to `ros2 run`."""
    import re

    text = (ROOT / "README.md").read_text()
    return sorted(set(re.findall(rf"ros2 run {PACKAGE} (\w+)", text)))


def test_ament_index_marker_and_package_xml():
    assert (PREFIX / "share/ament_index/resource_index/packages" / PACKAGE).is_file()
    tree = ET.parse(PREFIX / "share" / PACKAGE / "package.xml")
    assert tree.getroot().get("format") == "3"
    assert tree.findtext("name") == PACKAGE
    assert tree.findtext("export/build_type") == "ament_python"
    assert (PREFIX / "share" / PACKAGE / "config").is_dir()


def test_ament_index_finds_package():
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    env_prefix = os.environ.get("AMENT_PREFIX_PATH", "")
    os.environ["AMENT_PREFIX_PATH"] = str(PREFIX)
    try:
        assert Path(get_package_prefix(PACKAGE)) == PREFIX
        assert Path(get_package_share_directory("suspension_msgs")).is_dir()
    finally:
        os.environ["AMENT_PREFIX_PATH"] = env_prefix


def test_every_console_script_is_a_ros2_run_executable():
    scripts = console_scripts()
    assert "simulator" in scripts and "controller" in scripts
    for name in scripts:
        exe = PREFIX / "lib" / PACKAGE / name
        assert exe.is_file() and os.access(exe, os.X_OK), f"{exe} missing or not executable"
        assert (PREFIX / "bin" / name).is_file(), f"console command {name} missing"


def test_readme_names_only_installed_executables():
    named = readme_executables()
    assert named, "README shows no `ros2 run` command"
    missing = [n for n in named if not (PREFIX / "lib" / PACKAGE / n).is_file()]
    assert not missing, f"README names executables that are not installed: {missing}"


def test_every_entry_point_imports():
    """Every executable's target function exists (catches typos in setup.py)."""
    for name, target in console_scripts().items():
        module, func = target.split(":")
        code = f"import {module} as m; assert callable(m.{func})"
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
        assert res.returncode == 0, f"{name} -> {target}: {res.stderr[-500:]}"


def test_messages_import_with_clean_environment():
    res = subprocess.run([str(PREFIX / "bin" / "python"), "-c", "import suspension_msgs.msg as m; m.SuspensionState()"],
                         env={"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp")},
                         capture_output=True, text=True, cwd="/")
    assert res.returncode == 0, res.stderr[-1000:]


def test_every_offline_tool_answers_help():
    """The README promises --help on every tool (the node executables take ROS arguments)."""
    nodes = {"simulator", "vehicle_simulator", "recorder", "replay", "live_view"} | {
        n for n in console_scripts() if n.endswith("controller")}
    tools = sorted(set(console_scripts()) - nodes)
    assert "suspension_demo" in tools
    for name in tools:
        res = subprocess.run([str(PREFIX / "bin" / name), "--help"], capture_output=True, text=True, timeout=120)
        assert res.returncode == 0 and "usage" in res.stdout.lower(), f"{name} --help: {res.stderr[-500:]}"


@pytest.mark.ros
def test_every_per_law_executable_starts_declares_its_law_and_stops_on_sigint():
    """lib/semiactive_suspension/<law>_controller, as `ros2 run` starts it: the node's
    strategy parameter (asked over ROS) is its law, and SIGINT ends it with status 0.
    """
    procs = {law: subprocess.Popen([str(PREFIX / "lib" / PACKAGE / f"{law}_controller"), "--ros-args",
                                    "-r", f"__node:=exe_{law}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   text=True) for law in STRATEGIES}
    try:
        with ros_context() as ctx:
            probe = Node("probe", context=ctx)
            executor = make_executor(ctx, probe)
            for law in STRATEGIES:
                client = AsyncParameterClient(probe, f"exe_{law}")
                assert spin_until(executor, lambda: client.services_are_ready(), 60.0), (
                    f"{law}_controller never came up")
                future = client.get_parameters(["strategy"])
                assert spin_until(executor, future.done, 30.0)
                assert future.result().values[0].string_value == law
    finally:
        for proc in procs.values():
            proc.send_signal(signal.SIGINT)
        outputs = {law: proc.communicate(timeout=60)[0] for law, proc in procs.items()}
    for law, proc in procs.items():
        assert proc.returncode == 0, (law, outputs[law])
        assert f"[exe_{law}]: controller '{law}' at 0.001 s control period" in outputs[law], outputs[law]
        assert "Traceback" not in outputs[law], outputs[law]
