"""Nothing compiles on the clock: on an empty numba cache a realtime run is under control at once.

Issue #18 item 1. Each check runs in a child process with NUMBA_CACHE_DIR set to a fresh
empty folder (numba reads it at import).

The realtime run: simulator and controller nodes in-process on one executor, at a real-time
factor of 0.02 (50 ms of wall time per 1 ms period: slack for a loaded machine). Truth: a
kernel compiled at the run's first step stalls the clock for seconds (the loop then runs
hundreds of periods on one old command and the fail-safe engages); compiled at
construction, before the run's clock starts, every step applies a command at most 2 periods
old and no fail-safe engages. No wall-clock threshold: the limits are in periods.

The set-up's warm step: truth is numba's own count of cache misses (compiles) and of the
signatures each kernel has: after the warm step, building every built-in scenario and plant
preset misses nothing, and its first step adds no signature (it was compiled at construction).

The controller (issue 31 item 3): every law is one compiled kernel; on an empty cache a
controller compiles it when it is built (the node builds its controller at construction),
so its first period adds no signature; after the warm step building every controller
preset misses nothing.
"""
import dataclasses
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RTF = 0.02
DURATION_S = 0.1
#: Bounds a hang only: the child compiles every kernel from scratch (tens of seconds on a loaded machine).
CHILD_TIMEOUT_S = 600


def in_child(mode: str, *args: str, cache: str) -> dict:
    """Run this file as ``mode`` in a child process on numba cache folder ``cache``; its JSON answer."""
    done = subprocess.run([sys.executable, __file__, mode, *args], env={**os.environ, "NUMBA_CACHE_DIR": cache},
                          capture_output=True, text=True, timeout=CHILD_TIMEOUT_S, cwd=Path(__file__).parent)
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def realtime_run(scenario: str) -> None:
    """Child: one realtime run of ``scenario``; prints the final status as JSON."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from suspension_msgs.msg import SimStatus

    from ros_helpers import spin_until
    from suspension_ctrl.nodes.controller_node import ControllerNode
    from suspension_sim.nodes.simulator_node import SimulatorNode

    context = Context()
    rclpy.init(context=context)
    executor = EventsExecutor(context=context)
    overrides = [Parameter(name, value=value) for name, value in (
        ("scenario", scenario), ("mode", "realtime"), ("real_time_factor", RTF), ("duration_s", DURATION_S))]
    sim = SimulatorNode(parameter_overrides=overrides, context=context)
    nodes = [sim, ControllerNode(strategy="skyhook", context=context)]
    for node in nodes:
        executor.add_node(node)
    finished = spin_until(executor, lambda: sim.run_state == SimStatus.STATE_FINISHED, CHILD_TIMEOUT_S / 2)
    s = sim.status
    print(json.dumps({"finished": finished, "step": s.step, "n_steps": sim.simulation.n_steps,
                      "control_period_s": sim.simulation.scenario.control_period_s,
                      "commands_accepted": s.commands_accepted, "command_timeouts": s.command_timeouts,
                      "failsafe_active": s.failsafe_active, "command_age_max_s": s.command_age_max_s}))
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    context.try_shutdown()


def test_realtime_run_on_an_empty_numba_cache_is_under_control_from_its_first_period():
    with tempfile.TemporaryDirectory(prefix="numba_cache_") as cache:
        status = in_child("realtime", "mr_test1_bump", cache=cache)
        assert list(Path(cache).rglob("*.nbi")), "numba wrote nothing to NUMBA_CACHE_DIR: not the cache the run used"
    assert status["finished"] and status["step"] == status["n_steps"], status
    assert status["commands_accepted"] > 0, status
    assert status["command_timeouts"] == 0 and not status["failsafe_active"], \
        f"the fail-safe engaged: the loop waited on a compile after the clock started ({status})"
    assert status["command_age_max_s"] <= 2 * status["control_period_s"], \
        f"a command {status['command_age_max_s']} s old was applied: the run was not under control ({status})"


def construction_check() -> None:
    """Child: build and step once every built-in scenario, and every plant preset on the first.

    Prints as JSON the kernels numba had to compile (cache misses) and those a step added a
    signature to.
    """
    from numba.core.dispatcher import Dispatcher

    from suspension_common.params import config_names
    from suspension_sim.plant_factory import make_simulation
    from suspension_sim.scenario import list_scenarios, load_scenario

    scenarios = [load_scenario(name) for name in list_scenarios()]
    scenarios += [dataclasses.replace(scenarios[0], plant=plant) for plant in config_names("presets")]
    compiled_by_step = []
    for scenario in scenarios:
        sim = make_simulation(scenario)
        kernels = {f"{module.__name__}.{name}": obj for module in list(sys.modules.values())
                   if module.__name__.startswith("suspension") for name, obj in vars(module).items()
                   if isinstance(obj, Dispatcher)}
        before = {name: len(k.signatures) for name, k in kernels.items()}
        sim.advance(1.0)
        compiled_by_step += [f"{name} ({scenario.name} on {scenario.plant})" for name, k in kernels.items()
                             if len(k.signatures) > before[name]]
    print(json.dumps({"scenarios": len(scenarios), "compiled_by_step": compiled_by_step,
                      "cache_misses": sorted(name for name, k in kernels.items() if k.stats.cache_misses)}))


def controller_check() -> None:
    """Child: build every controller preset and step it once.

    Prints as JSON the law kernels numba had to compile (cache misses) and those the first
    step added a signature to (a compile on the clock).
    """
    from numba.core.dispatcher import Dispatcher

    from suspension_ctrl import law_kernels
    from suspension_ctrl.measurements import Measurements
    from suspension_ctrl.registry import STRATEGIES, controller_from_preset

    kernels = {name: obj for name, obj in vars(law_kernels).items() if isinstance(obj, Dispatcher)}
    compiled_by_step = []
    for strategy in STRATEGIES:
        controller = controller_from_preset(strategy)
        before = {name: len(k.signatures) for name, k in kernels.items()}
        controller.step(Measurements(controller.dt_s, 0.1, 0.0, 0.1, 0.0))
        compiled_by_step += [f"{name} ({strategy})" for name, k in kernels.items() if len(k.signatures) > before[name]]
    print(json.dumps({"kernels": sorted(kernels), "compiled_by_step": compiled_by_step,
                      "cache_misses": sorted(name for name, k in kernels.items() if k.stats.cache_misses)}))


def test_a_controller_on_an_empty_numba_cache_compiles_at_construction_not_at_its_first_period():
    with tempfile.TemporaryDirectory(prefix="numba_cache_") as cache:
        result = in_child("controller", cache=cache)
    assert "controller_step" in result["kernels"] and result["cache_misses"], result   # it did compile
    assert not result["compiled_by_step"], f"law kernels compiled at a first period, not at construction: {result}"


def test_after_the_set_up_warm_step_building_a_built_in_scenario_compiles_nothing():
    spec = importlib.util.spec_from_file_location("bootstrap", ROOT / "scripts" / "bootstrap.py")
    bootstrap = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bootstrap)
    with tempfile.TemporaryDirectory(prefix="numba_cache_") as cache:
        bootstrap.warm_compile_cache({**os.environ, "NUMBA_CACHE_DIR": cache})
        result = in_child("construct", cache=cache)
        controllers = in_child("controller", cache=cache)
    assert not controllers["cache_misses"], f"law kernels the set-up's warm step left uncompiled: {controllers}"
    assert result["scenarios"] >= 2, result
    assert not result["compiled_by_step"], f"kernels compiled at a run's first step, not at construction: {result}"
    assert not result["cache_misses"], f"kernels the set-up's warm step left uncompiled: {result}"


if __name__ == "__main__":
    {"realtime": realtime_run, "construct": construction_check, "controller": controller_check}[sys.argv[1]](
        *sys.argv[2:])
