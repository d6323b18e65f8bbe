"""The main job (``make demo``): controllers against the MR study's tests, through ROS 2.

For every scenario x controller preset it starts, in one process, the simulator node
(lockstep), the controller node and the recorder node; the run ends when the recorder has
closed its bag on the simulator's end-of-scenario status. Each bag is then read back and
analysed: ride comfort, road holding, suspension travel, and the stress and fatigue of the
lower control arm under the recorded strut force. The same runs stepped by the offline
runner are compared with the bags bit for bit, which shows the ROS loop added nothing.

Output: a table on the console and a folder with the bags, report.md/.html and plots.

``--vehicle``: the full vehicle instead (:func:`vehicle_demo`): braking over bumps and
cornering, passive (the best constant current of an offline sweep) against modal and
per-corner Skyhook, through the vehicle ROS loop and compared with offline (``--offline``: no ROS).
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.task import Future

from suspension_common.errors import ParameterError, RunTimeoutError
from suspension_common.ros.spin import make_executor, spin_until_done
from suspension_common.tool import tool_main
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_ctrl.registry import controller_from_preset, load_controller_preset
from suspension_sim.analysis import plots
from suspension_sim.analysis.metrics import METRIC_INFO, compute_metrics, read_state
from suspension_sim.analysis.report import Report
from suspension_sim.analysis.scenario_matrix import metric_references
from suspension_sim.bag.completeness import add_allow_incomplete_option, require_complete
from suspension_sim.nodes.recorder_node import RecorderNode
from suspension_sim.nodes.simulator_node import SimulatorNode
from suspension_sim.plant.presets import load_plant_preset
from suspension_sim.runner import run_offline
from suspension_sim.scenario import load_scenario
from suspension_sim.stress.component import load_component
from suspension_sim.stress.postprocess import analyse
from suspension_ctrl.vehicle import load_vehicle_controller_preset, make_vehicle_controller
from suspension_sim.analysis.vehicle_metrics import VEHICLE_METRIC_INFO, vehicle_metrics
from suspension_sim.vehicle import VEHICLE_FIELDS, VehicleTrajectory, run_vehicle_offline
from suspension_sim.bag.reader import BagSource
from suspension_sim.nodes.vehicle_simulator_node import VehicleSimulatorNode
from suspension_sim.ros.vehicle_convert import vehicle_values
from suspension_ctrl.nodes.vehicle_controller_node import VehicleControllerNode
from suspension_common.topics import VEHICLE_COMMAND_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC
from rclpy.serialization import deserialize_message
from suspension_sim.vehicle.scenario import load_vehicle_scenario

DEFAULT_SCENARIOS = ("mr_test1_bump", "mr_test2_iso_d")
DEFAULT_CONTROLLERS = ("passive", "feb", "mix1")
STRESS_COMPONENT = "lower_a_arm"
#: Fields compared between the ROS bag and the offline run.
IDENTITY_FIELDS = ("z_s_m", "a_s_mps2", "z_u_m", "z_def_m", "z_t_m", "damper_force_n", "current_a", "command_a")


def run_nodes(make_nodes, what: str, timeout_s: float) -> None:
    """Spin the nodes ``make_nodes(context)`` yields (a recorder among them) in a ROS context of their own.

    The run is over when the recorder has closed its bag (it then shuts the context down).
    """
    context = Context()
    rclpy.init(context=context)
    executor = make_executor(context)
    closed = Future()
    context.on_shutdown(lambda: closed.done() or closed.set_result(True))
    nodes = []
    try:
        for node in make_nodes(context):
            nodes.append(node)
            executor.add_node(node)
        spin_until_done(executor, closed, timeout_s)
        if context.ok():
            raise RunTimeoutError(f"{what} did not finish within {timeout_s:g} s")
    finally:
        for node in nodes:
            hook = getattr(node, "on_shutdown", None)
            if hook is not None:
                hook()
            executor.remove_node(node)
            node.destroy_node()
        context.try_shutdown()


def run_through_ros(scenario: str, controller_preset: str, bag_dir: Path, timeout_s: float) -> None:
    """One lockstep run of simulator + controller + recorder in their own ROS context."""
    strategy, period_s, law_params = load_controller_preset(controller_preset)

    def make_nodes(context):
        # created one by one, so that a failing constructor leaves the ones before it to be cleaned up
        yield RecorderNode(context=context, parameter_overrides=[Parameter("output", value=str(bag_dir))])
        yield ControllerNode(strategy=strategy, context=context, parameter_overrides=[
            Parameter("control_period_s", value=period_s),
            *(Parameter(name, value=value) for name, value in law_params.items())])
        yield SimulatorNode(context=context, parameter_overrides=[
            Parameter("scenario", value=scenario), Parameter("control_period_s", value=period_s),
            Parameter("wait_for_subscribers", value=2)])

    run_nodes(make_nodes, f"{scenario} / {controller_preset}", timeout_s)


def identical_to_offline(scenario: str, controller_preset: str, state: dict) -> bool:
    """Whether a recorded run's states equal the offline runner's bit for bit (IDENTITY_FIELDS)."""
    sc = load_scenario(scenario)
    traj = run_offline(sc, controller_from_preset(controller_preset, sc.control_period_s))
    return all(np.array_equal(traj[f], state[f]) for f in IDENTITY_FIELDS)


def stress_summary(state: dict) -> dict[str, float]:
    """Peak von Mises, yield safety factor, dynamic load factor and damage (per run, per km) at the arm's worst point.

    Damage per km is NaN where the run is too short to stand for a road (:func:`.stress.postprocess.damage_basis_of`).
    """
    result = analyse(load_component(STRESS_COMPONENT), state, mode="quasi_static")
    crit = result.critical
    return {"peak_von_mises_mpa": crit.peak_von_mises_pa / 1e6, "safety_factor_yield": crit.safety_factor_yield,
            "dynamic_load_factor": crit.dynamic_load_factor, "fatigue_damage_per_event": crit.damage,
            "fatigue_damage_per_km": crit.damage_per_km}


COLUMNS = (  # (key, header, scale, format)
    ("a_w_rms_mps2", "Wk RMS a_s [m/s2]", 1.0, "{:.3f}"),
    ("a_s_peak_mps2", "peak a_s [m/s2]", 1.0, "{:.2f}"),
    ("tire_load_rms_ratio", "RMS dyn. tire load / static", 1.0, "{:.3f}"),
    ("z_t_peak_m", "peak z_t [mm]", 1e3, "{:.1f}"),
    ("z_def_rms_m", "RMS z_def [mm]", 1e3, "{:.1f}"),
    ("stroke_usage", "stroke usage", 1.0, "{:.2f}"),
    ("lift_off_time_s", "lift-off [s]", 1.0, "{:.3f}"),
    ("peak_von_mises_mpa", "arm peak vM [MPa]", 1.0, "{:.1f}"),
    ("safety_factor_yield", "arm SF yield", 1.0, "{:.2f}"),
    ("fatigue_damage_per_event", "arm damage / run", 1.0, "{:.2e}"),
    ("fatigue_damage_per_km", "arm damage/km (nan: run too short)", 1.0, "{:.2e}"),
)


def table(rows: list[dict]) -> str:
    """The Markdown results table: one row per scenario and controller, COLUMNS plus ROS == offline."""
    header = ["scenario", "controller"] + [c[1] for c in COLUMNS] + ["ROS == offline"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        cells = [r["scenario"], r["controller"]] + [fmt.format(r[key] * scale) for key, _, scale, fmt in COLUMNS]
        cells.append("yes" if r["identical"] else "NO")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(out: Path, rows: list[dict], states: dict) -> Path:
    """Write the demo report (table and figures) into ``out``; returns its path."""
    rep = Report("Semi-active suspension demo: MR study Test 1 and Test 2 through ROS 2")
    rep.heading("What ran")
    rep.paragraph("Each row is one lockstep closed loop of the simulator, controller and recorder nodes over "
                  "ROS 2 topics, recorded as an MCAP bag (in bags/), then analysed from the bag. "
                  "'ROS == offline' says whether the bag equals the offline runner bit for bit. Stress columns: "
                  f"the '{STRESS_COMPONENT}' component model (config/fe) under the recorded strut force, "
                  "quasi-static, at its most critical recovery point.")
    rep.heading("Results")
    rep.paragraph(table(rows))
    rep.heading("Time histories")
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        runs = {c: s for (sc, c), s in states.items() if sc == scenario}
        rep.image(plots.plot_time_histories(runs, scenario, out / "figures" / f"time_{scenario}.png"),
                  f"{scenario}: body acceleration, deflections and damper current per controller")
    rep.heading("Metric definitions")
    rep.table(["metric", "unit", "meaning"], [[m, u, d] for m, (u, d) in METRIC_INFO.items()])
    return rep.write(out, "report")[0]


VEHICLE_SCENARIOS = ("braking_over_bumps", "cornering")
VEHICLE_CONTROLLERS = ("vehicle_modal_skyhook", "vehicle_modal_skyhook_ff", "vehicle_corner_skyhook")
#: The passive reference's sweep [A]: the soft and hard ends of the MR damper and steps between.
PASSIVE_SWEEP_A = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.5)
#: What picks the passive reference and judges the laws: the ISO 2631-1 point vibration total value.
VEHICLE_CRITERION = "a_v_mps2"
#: Relative differences below this are reported as none: a deterministic run has no noise, but the model
#: (linearised corners, no seat, no tire lateral forces) does not support finer distinctions.
VEHICLE_SMALL = 0.03
VEHICLE_COLUMNS = (  # (key, header, scale, format)
    ("a_v_mps2", "a_v ISO [m/s2]", 1.0, "{:.3f}"),
    ("heave_a_w_rms_mps2", "heave Wk [m/s2]", 1.0, "{:.3f}"),
    ("pitch_a_w_rms_radps2", "pitch We [rad/s2]", 1.0, "{:.3f}"),
    ("roll_a_w_rms_radps2", "roll We [rad/s2]", 1.0, "{:.3f}"),
    ("pitch_peak_rad", "peak pitch [deg]", 180.0 / np.pi, "{:.2f}"),
    ("roll_peak_rad", "peak roll [deg]", 180.0 / np.pi, "{:.2f}"),
    ("tire_load_rms_ratio_worst", "worst RMS dyn. tire load / static", 1.0, "{:.3f}"),
    ("tire_load_min_ratio", "min tire load / static", 1.0, "{:.3f}"),
    ("lift_off_time_s", "lift-off [s]", 1.0, "{:.3f}"),
)


VEHICLE_TOPIC_TYPES = {VEHICLE_STATE_TOPIC: "suspension_msgs/msg/VehicleState",
                       VEHICLE_COMMAND_TOPIC: "suspension_msgs/msg/VehicleCommand",
                       VEHICLE_STATUS_TOPIC: "suspension_msgs/msg/SimStatus"}


def run_vehicle_through_ros(scenario: str, strategy: str, params: dict, period_s: float, bag_dir: Path,
                            timeout_s: float) -> np.ndarray:
    """One lockstep run of the vehicle simulator, vehicle controller and recorder nodes; the recorded samples."""
    def make_nodes(context):
        yield RecorderNode(context=context, parameter_overrides=[
            Parameter("output", value=str(bag_dir)), Parameter("topics", value=list(VEHICLE_TOPIC_TYPES)),
            Parameter("topic_types", value=[f"{t}={k}" for t, k in VEHICLE_TOPIC_TYPES.items()])])
        yield VehicleControllerNode(strategy=strategy, context=context, parameter_overrides=[
            Parameter("control_period_s", value=period_s),
            *(Parameter(name, value=value) for name, value in params.items())])
        yield VehicleSimulatorNode(context=context, parameter_overrides=[
            Parameter("scenario", value=scenario), Parameter("control_period_s", value=period_s),
            Parameter("wait_for_subscribers", value=2)])

    run_nodes(make_nodes, f"{scenario} / {strategy}", timeout_s)
    source = BagSource(bag_dir)
    raw = list(source.messages())
    cls = source.installed_class(VEHICLE_STATE_TOPIC)
    return np.array([vehicle_values(deserialize_message(m.data, cls)) for m in raw if m.topic == VEHICLE_STATE_TOPIC])


def vehicle_run(scenario: str, controller, duration_s: float | None = None,
                ros: tuple[str, dict, Path, float] | None = None) -> dict:
    """One vehicle run's metrics and invalid-input count, offline, or also through the ROS loop.

    ``ros`` = (strategy, params, bag folder, timeout): the recorded samples are the ones analysed,
    and ``identical`` says whether they equal the offline run's bit for bit.
    """
    sc = load_vehicle_scenario(scenario)
    if ros is not None and duration_s is not None:
        raise ParameterError(f"duration_s = {duration_s} s is for offline runs only; the ROS loop runs the "
                             "scenario file's duration_s")
    run = sc.run if duration_s is None else dataclasses.replace(sc.run, duration_s=duration_s)
    traj = run_vehicle_offline(sc.params, run, controller.bind(VEHICLE_FIELDS))
    identical = None
    if ros is not None:
        strategy, params, bag, timeout_s = ros
        recorded = run_vehicle_through_ros(scenario, strategy, params, sc.control_period_s, bag, timeout_s)
        identical = recorded.shape == traj.values.shape and bool(np.array_equal(recorded, traj.values))
        traj = VehicleTrajectory(recorded, sc.params.name)
    return {"scenario": sc.name, "controller": controller.name, **vehicle_metrics(traj, sc.params),
            "invalid_inputs": sum(controller.invalid_input_counts), "identical": identical}


def best_passive(scenario: str, duration_s: float | None = None) -> tuple[dict, list[dict]]:
    """The passive sweep's row with the lowest :data:`VEHICLE_CRITERION`, and every sweep row."""
    sweep, period_s = [], load_vehicle_scenario(scenario).control_period_s
    for current_a in PASSIVE_SWEEP_A:
        controller = make_vehicle_controller("passive", {"passive.current_a": current_a}, period_s)
        row = vehicle_run(scenario, controller, duration_s)
        sweep.append({**row, "controller": f"passive {current_a:g} A", "current_a": current_a})
    return min(sweep, key=lambda r: r[VEHICLE_CRITERION]), sweep


def vehicle_verdict(row: dict, reference: dict) -> str:
    """One line: comfort (a_v), road holding (worst RMS tire load), body attitude against the passive reference."""
    parts = []
    for key, what in ((VEHICLE_CRITERION, "comfort a_v"), ("tire_load_rms_ratio_worst", "road holding"),
                      ("pitch_peak_rad", "peak pitch"), ("roll_peak_rad", "peak roll")):
        change = row[key] / reference[key] - 1.0
        if abs(change) < VEHICLE_SMALL:
            parts.append(f"{what}: no clear difference ({change:+.1%}, below {VEHICLE_SMALL:.0%})")
        else:
            parts.append(f"{what}: {'better' if change < 0 else 'worse'} by {abs(change):.1%}")
    return "; ".join(parts)


def vehicle_table(rows: list[dict]) -> str:
    """The Markdown table of the vehicle demo: VEHICLE_COLUMNS per scenario and controller (and ROS == offline)."""
    ros = any(r["identical"] is not None for r in rows)
    header = ["scenario", "controller"] + [c[1] for c in VEHICLE_COLUMNS] + (["ROS == offline"] if ros else [])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        cells = [r["scenario"], r["controller"]] + [fmt.format(r[k] * scale) for k, _, scale, fmt in VEHICLE_COLUMNS]
        if ros:
            cells.append({True: "yes", False: "NO", None: "-"}[r["identical"]])
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def vehicle_demo(out: Path, scenarios=VEHICLE_SCENARIOS, controllers=VEHICLE_CONTROLLERS,
                 duration_s: float | None = None,
                 ros_timeout_s: float | None = None) -> tuple[list[dict], list[str], Path]:
    """Rows (best passive first, then each law, per scenario), verdict lines and the report path.

    ``ros_timeout_s``: run the best passive current and the laws through the vehicle ROS loop too (bags in
    ``out/bags``), with this wall-time limit per run; None: offline only. The sweep is offline either way.
    """
    rows, verdicts, sweeps = [], [], []
    for scenario in scenarios:
        print(f"[demo] {scenario}: passive sweep {', '.join(f'{i:g}' for i in PASSIVE_SWEEP_A)} A ...", flush=True)
        reference, sweep = best_passive(scenario, duration_s)
        sweeps += sweep
        sc = load_vehicle_scenario(scenario)
        runs = [(f"best {reference['controller']}", "passive", {"passive.current_a": reference["current_a"]})]
        runs += [(Path(preset).stem, *load_vehicle_controller_preset(preset)[::2]) for preset in controllers]
        for k, (label, strategy, params) in enumerate(runs):
            bag = out / "bags" / f"{sc.name}__{label.replace(' ', '_')}"
            ros = None if ros_timeout_s is None else (strategy, dict(params), bag, ros_timeout_s)
            print(f"[demo] {scenario} / {label}{' through ROS' if ros else ''} ...", flush=True)
            row = {**vehicle_run(scenario, make_vehicle_controller(strategy, params, sc.control_period_s), duration_s,
                                 ros),
                   "controller": label}
            rows.append(row)
            if k == 0:
                reference = row
                continue
            verdicts.append(f"{row['scenario']} / {label}: {vehicle_verdict(row, reference)}"
                            + (f"; {row['invalid_inputs']} fail-safe steps" if row["invalid_inputs"] else ""))
    how = ("Each law and the best passive current ran through the vehicle ROS loop (vehicle simulator, vehicle "
           "controller and recorder nodes, lockstep), were analysed from the bags in bags/, and compared with the "
           "offline run ('ROS == offline')." if ros_timeout_s is not None else "Offline runs only.")
    rep = Report("Semi-active suspension demo: the full vehicle, passive against modal and per-corner Skyhook")
    rep.heading("What ran")
    rep.paragraph("The 7-DOF vehicle (config/vehicles/vehicle_sedan.yaml, docs/vehicle.md) on the vehicle scenarios "
                  "(config/vehicle_scenarios). The passive reference is the constant current of the (offline) sweep "
                  f"{', '.join(f'{i:g}' for i in PASSIVE_SWEEP_A)} A with the lowest ISO 2631-1 point vibration total "
                  "value a_v (Wk heave at the CG, We pitch and roll with the seat's axis factors), so no law is "
                  f"compared with a badly chosen passive damper. {how}")
    rep.heading("Results")
    rep.paragraph(vehicle_table(rows))
    rep.heading("Verdict")
    rep.paragraph(f"Relative to the best passive current; differences under {VEHICLE_SMALL:.0%} are called none.")
    for line in verdicts:
        rep.paragraph(line)
    rep.heading("Passive sweep")
    rep.paragraph(vehicle_table(sweeps))
    rep.heading("Metric definitions")
    rep.table(["metric", "unit", "meaning"], [[m, u, d] for m, (u, d) in VEHICLE_METRIC_INFO.items()
                                              if m in {c[0] for c in VEHICLE_COLUMNS}])
    return rows, verdicts, rep.write(out, "report")[0]


@tool_main("suspension_demo")
def main(argv=None) -> int:
    """Console script ``suspension_demo``: every scenario x controller through ROS, recorded, analysed, reported."""
    parser = argparse.ArgumentParser(prog="suspension_demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("demo_out"), help="output folder (default: demo_out)")
    parser.add_argument("--scenarios", nargs="+", default=list(DEFAULT_SCENARIOS),
                        help="scenario names (config/scenarios) or params files")
    parser.add_argument("--controllers", nargs="+", default=list(DEFAULT_CONTROLLERS),
                        help="controller presets (config/controllers) or params files")
    parser.add_argument("--timeout", type=float, default=600.0, help="wall-time limit per run [s]")
    parser.add_argument("--vehicle", action="store_true",
                        help="the full vehicle instead: braking over bumps and cornering, passive against modal and "
                             "per-corner Skyhook through the vehicle ROS loop (--scenarios / --controllers: vehicle "
                             "ones)")
    parser.add_argument("--offline", action="store_true", help="with --vehicle: offline runs only, no ROS")
    add_allow_incomplete_option(parser)
    args = parser.parse_args(argv)

    stamp = time.strftime("%Y%m%d_%H%M%S")
    out = args.out / stamp
    if args.vehicle:
        scenarios = VEHICLE_SCENARIOS if args.scenarios == list(DEFAULT_SCENARIOS) else args.scenarios
        controllers = VEHICLE_CONTROLLERS if args.controllers == list(DEFAULT_CONTROLLERS) else args.controllers
        rows, verdicts, report = vehicle_demo(out, scenarios, controllers,
                                              ros_timeout_s=None if args.offline else args.timeout)
        print()
        print(vehicle_table(rows))
        print("\n" + "\n".join(verdicts))
        print(f"\nReport: {report}")
        return 0 if all(r["identical"] is not False for r in rows) else 1
    (out / "bags").mkdir(parents=True, exist_ok=True)
    rows, states = [], {}
    for scenario in args.scenarios:
        references = metric_references(load_plant_preset(load_scenario(scenario).plant))
        for preset in args.controllers:
            label = Path(preset).stem
            bag = out / "bags" / f"{Path(scenario).stem}__{label}"
            print(f"[demo] {scenario} / {label}: running through ROS ...", flush=True)
            t0 = time.monotonic()
            run_through_ros(scenario, preset, bag, args.timeout)
            verdict = require_complete(bag, args.allow_incomplete)
            if not verdict.complete:
                print(f"[demo]   warning: {verdict.text()}", file=sys.stderr, flush=True)
                label = verdict.mark(label)   # in the table and on every figure
            state = read_state(bag)
            row = {"scenario": Path(scenario).stem, "controller": label,
                   **compute_metrics(state, **references),
                   **stress_summary(state), "identical": identical_to_offline(scenario, preset, state)}
            rows.append(row)
            states[(row["scenario"], label)] = state
            print(f"[demo]   {len(state['seq'])} states recorded in {time.monotonic() - t0:.1f} s -> {bag}",
                  flush=True)
    report = write_report(out, rows, states)
    print()
    print(table(rows))
    print(f"\nReport: {report}\nBags:   {out / 'bags'}")
    return 0 if all(r["identical"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
