"""The launch file and its params file are correct without `launch` installed.

The launch file is checked statically (every executable it starts is installed, the
params file it defaults to exists); the params file is checked live: each node built
from it with `--params-file` takes its section's values.
"""
import ast
from importlib import metadata
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "launch" / "suspension_loop.launch.py"
LOOP = ROOT / "config" / "loop.yaml"


def launch_calls():
    tree = ast.parse(LAUNCH.read_text())
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") in
            ("Node", "DeclareLaunchArgument")]


def module_constants():
    """Module-level NAME = "constant" assignments of the launch file."""
    tree = ast.parse(LAUNCH.read_text())
    return {t.id: n.value.value for n in tree.body if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)
            for t in n.targets if isinstance(t, ast.Name)}


def keywords(call):
    return {k.arg: k.value for k in call.keywords}


def test_launch_file_starts_installed_executables_with_one_params_file():
    scripts = {e.name for e in metadata.distribution("semiactive_suspension").entry_points
               if e.group == "console_scripts"}
    calls = launch_calls()
    nodes = [keywords(c) for c in calls if c.func.id == "Node"]
    args = {c.args[0].value: keywords(c) for c in calls if c.func.id == "DeclareLaunchArgument"}
    assert len(nodes) == 3
    executables = set()
    for node in nodes:
        exe = node["executable"]
        executables.add(exe.value if isinstance(exe, ast.Constant) else args["controller"]["default_value"].value)
        package = node["package"]
        assert (module_constants()[package.id] if isinstance(package, ast.Name) else package.value) \
            == "semiactive_suspension"
        assert node["name"].value in ("simulator", "controller", "recorder")
    assert executables == {"simulator", "controller", "recorder"} and executables <= scripts
    default = args["params_file"]["default_value"]
    parts = [e.value for e in default.args[0].elts if isinstance(e, ast.Constant)]
    assert parts == ["config", "loop.yaml"] and LOOP.is_file()


def test_loop_params_file_has_a_section_per_launched_node():
    doc = yaml.safe_load(LOOP.read_text())
    assert set(doc) == {"simulator", "controller", "recorder"}
    assert all("ros__parameters" in section for section in doc.values())


@pytest.mark.parametrize("module, cls, name", [
    ("suspension_sim.nodes.simulator_node", "SimulatorNode", "simulator"),
    ("suspension_ctrl.nodes.controller_node", "ControllerNode", "controller"),
    ("suspension_sim.nodes.recorder_node", "RecorderNode", "recorder"),
])
def test_each_node_takes_its_section_of_the_loop_params_file(module, cls, name, tmp_path):
    import importlib

    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    expected = yaml.safe_load(LOOP.read_text())[name]["ros__parameters"]
    context = Context()
    rclpy.init(context=context, args=["--ros-args", "--params-file", str(LOOP)])
    try:
        overrides = [Parameter("output", value=str(tmp_path / "bag"))] if name == "recorder" else []
        node = getattr(importlib.import_module(module), cls)(context=context, parameter_overrides=overrides)
        for key, value in expected.items():
            if name == "recorder" and key == "output":
                continue
            got = node.get_parameter(key).value
            assert (list(got) if isinstance(value, list) else got) == value, key
        hook = getattr(node, "on_shutdown", None)
        if hook:
            hook()
        node.destroy_node()
    finally:
        context.try_shutdown()
