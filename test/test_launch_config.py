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
    assert executables == {"simulator", "feb_controller", "recorder"} and executables <= scripts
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


def _launch_tree():
    return ast.parse(LAUNCH.read_text())


def test_the_launch_ends_with_the_run_unless_kept_alive():
    """A handler shuts the launch down when the recorder exits, unless keep_alive; the
    simulator's shutdown_on_finish is the negation of keep_alive (default false).
    """
    tree = _launch_tree()
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    args = {c.args[0].value: keywords(c) for c in calls if getattr(c.func, "id", "") == "DeclareLaunchArgument"}
    assert args["keep_alive"]["default_value"].value == "false"
    assigned = {t.id: n.value for n in ast.walk(tree) if isinstance(n, ast.Assign)
                for t in n.targets if isinstance(t, ast.Name)}
    handlers = {}
    for call in calls:
        if getattr(call.func, "id", "") == "RegisterEventHandler":
            on_exit = call.args[0]
            assert on_exit.func.id == "OnProcessExit"
            target = assigned[keywords(on_exit)["target_action"].id]
            handlers[keywords(target)["executable"].value] = (call, keywords(on_exit)["on_exit"])
    assert set(handlers) == {"recorder", "simulator"}
    call, emitted = handlers["recorder"]
    assert [e.func.id for e in emitted.elts] == ["EmitEvent"]
    assert keywords(emitted.elts[0])["event"].func.id == "Shutdown"
    condition = keywords(call)["condition"]
    assert condition.func.id == "UnlessCondition" and condition.args[0].id == "keep_alive"
    # A simulator that fails ends the launch whatever keep_alive says: the handler's
    # function shuts down on a non-zero exit status only.
    call, function = handlers["simulator"]
    assert "condition" not in keywords(call)
    body = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == function.id)
    test = next(n.test for n in ast.walk(body) if isinstance(n, ast.If))
    assert ast.unparse(test) == "event.returncode != 0"
    assert "Shutdown" in ast.unparse(next(n for n in ast.walk(body) if isinstance(n, ast.If)).body[0])
    simulator = next(keywords(c) for c in calls if getattr(c.func, "id", "") == "Node"
                     and keywords(c)["executable"].value == "simulator")
    overrides = simulator["parameters"].elts[1]
    value = dict(zip((k.value for k in overrides.keys), overrides.values))["shutdown_on_finish"]
    assert value.func.id == "NotSubstitution" and value.args[0].id == "keep_alive"


def test_the_nodes_of_the_launch_end_by_themselves_after_the_run(tmp_path):
    """What the launch relies on, with the launch's params file: the simulator (with
    shutdown_on_finish, as the launch sets it) and the recorder exit 0 after the run, the
    bag complete; only the controller is left for the launch's shutdown.
    """
    import signal
    import subprocess
    import sys

    from suspension_sim.bag.completeness import check_bag

    bin_dir = Path(sys.prefix) / "bin"
    common = ["--ros-args", "--params-file", str(LOOP)]
    bag = tmp_path / "bag"
    procs = {
        "recorder": [str(bin_dir / "recorder"), *common, "-p", f"output:={bag}"],
        "controller": [str(bin_dir / "controller"), *common],
        "simulator": [str(bin_dir / "simulator"), *common, "-p", "scenario:=mr_test1_bump", "-p", "duration_s:=0.5",
                      "-p", "shutdown_on_finish:=true"],
    }
    running = {name: subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
               for name, cmd in procs.items()}
    try:
        for name in ("simulator", "recorder"):
            try:
                code = running[name].wait(timeout=180)
            except subprocess.TimeoutExpired:
                pytest.fail(f"{name} did not exit after the run")
            assert code == 0, running[name].stdout.read()[-2000:]
        assert running["controller"].poll() is None      # the launch's handler shuts it down
        verdict = check_bag(bag)
        assert verdict.complete, verdict.reasons
    finally:
        for p in running.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
