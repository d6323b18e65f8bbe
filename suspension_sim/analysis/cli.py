"""Command-line tools of the offline analysis (argparse; each prints --help).

suspension_metrics        metrics of recorded runs (bag folders, trajectory .npz/.csv files)
suspension_freq_response  stepped-sine gain maps per current and per controller + report
suspension_matrix         controllers x scenarios table, plots and report
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable, Sequence

from suspension_common.tool import tool_main
from suspension_ctrl.registry import load_controller_preset
from suspension_common.topics import STATE_TOPIC, STATUS_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC
from ..bag.completeness import add_allow_incomplete_option, require_complete
from ..bag.reader import read_bag
from ..plant.presets import load_plant_preset
from ..vehicle.params import load_vehicle_preset
from .frequency_response import DEFAULT_GRID_FILE, controller_map, current_map, load_grid
from .metrics import METRIC_INFO, compute_metrics, read_state
from .report import Report, frequency_report, matrix_report
from .run_timing import TIMING_INFO, read_run_timing
from .vehicle_metrics import VEHICLE_METRIC_INFO, vehicle_metrics
from .scenario_matrix import DEFAULT_MATRIX_FILE, SAVE_FORMATS, load_matrix, metric_references, run_matrix


def _run(main: Callable[[argparse.Namespace], int], parser: argparse.ArgumentParser,
         argv: Sequence[str] | None) -> int:
    args = parser.parse_args(argv)
    return tool_main(parser.prog)(main)(args)


# --- metrics ----------------------------------------------------------------------------
def _read_run(source: str, plant: str | None, t_start_s: float) -> tuple[str, dict[str, float], dict, str]:
    """(plant, metrics, their METRIC_INFO, status topic) of one input: a quarter-car run, or a vehicle bag's."""
    if Path(source).is_dir():   # a bag: the quarter car's state topic, else the vehicle's
        topics = read_bag(source)
        if STATE_TOPIC not in topics and VEHICLE_STATE_TOPIC in topics:
            state = topics[VEHICLE_STATE_TOPIC]
            name = plant or str(state["plant"][0])
            return (name, vehicle_metrics(state, load_vehicle_preset(name), t_start_s), VEHICLE_METRIC_INFO,
                    VEHICLE_STATUS_TOPIC)
    state = read_state(source)
    name = plant or str(state["plant"][0])
    return (name, compute_metrics(state, **metric_references(load_plant_preset(name)), t_start_s=t_start_s),
            METRIC_INFO, STATUS_TOPIC)


def _metrics(args: argparse.Namespace) -> int:
    rows, incomplete, timings, loops = [], [], [], []
    for source in args.inputs:
        verdict = require_complete(source, args.allow_incomplete)
        if not verdict.complete:
            print(f"warning: {verdict.text()}", file=sys.stderr)
            incomplete.append(verdict.text())
        plant, metrics, info, status_topic = _read_run(source, args.plant, args.t_start)
        rows.append((verdict.mark(Path(source).name), plant, metrics, info))
        timings.append(read_run_timing(source, status_topic))
        loops.append(verdict.loop)
    for (name, plant, m, info), timing, loop in zip(rows, timings, loops):
        print(f"{name} ({plant})")
        if loop is not None:
            print(f"  {loop.text()}")
        for key, (unit, meaning) in info.items():
            print(f"  {key:28s} {m[key]:12.5g} {unit:7s} {meaning}")
        if timing is not None:
            print(f"  timing: {timing.text()}")
            for key, value in timing.values.items():
                unit, meaning = TIMING_INFO[key]
                print(f"  {key:28s} {value:12.5g} {unit:7s} {meaning}")
    if args.out:
        rep = Report("Ride and handling metrics")
        for text in incomplete:
            rep.paragraph(f"**Warning: {text}.** Its metrics describe only what was recorded.")
        for (name, *_), loop in zip(rows, loops):
            if loop is not None and loop.unanswered:
                rep.paragraph(f"**{name}**: {loop.text()} (not a recording loss: the controller skipped "
                              "them and the plant kept its previous command).")
        for heading, info in (("Metrics", METRIC_INFO), ("Vehicle metrics", VEHICLE_METRIC_INFO)):
            table = [[name, plant, *(m[k] for k in info)] for name, plant, m, kind in rows if kind is info]
            if table:
                rep.heading(heading)
                rep.table(["run", "plant", *info], table)
        realtime = [(row[0], t) for row, t in zip(rows, timings) if t is not None and t.values]
        if realtime:
            rep.heading("Realtime timing")
            rep.paragraph("Each run from its start to its last status: step lateness against the schedule, "
                          "deadline misses and the age of the applied command (simulated time).")
            rep.table(["run", *TIMING_INFO], [[name, *(t.values[k] for k in TIMING_INFO)] for name, t in realtime])
        md, page = rep.write(args.out, "metrics")
        print(f"report: {md} and {page}")
    return 0


def metrics_main(argv: Sequence[str] | None = None) -> int:
    """Run ``suspension_metrics``: print (and optionally report) the metrics of recorded runs.

    Parameters
    ----------
    argv : sequence of str, optional
        ``suspension_metrics`` arguments (bag folders or trajectory files, options); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 once every input is evaluated; 2 for bad input, 130 for Ctrl-C,
        as every tool (:func:`~suspension_common.tool.tool_main`).
    """
    p = argparse.ArgumentParser(prog="suspension_metrics", description=(
        "Ride and handling metrics (SPEC sec. 7) of recorded runs: a rosbag2 folder with "
        "/suspension/state, or a trajectory .npz/.csv written by the offline runner; a vehicle bag (/vehicle/state) "
        "gets the vehicle metrics (body heave, pitch, roll, per-corner road holding, load transfer; docs/vehicle.md). "
        "For a bag of a realtime run also its timing (step lateness, deadline misses, command age) from its last "
        "status."))
    p.add_argument("inputs", nargs="+", help="bag folders or trajectory files")
    p.add_argument("--plant", help="plant preset (static load, stroke), or vehicle preset of a vehicle bag; "
                   "default: the run's plant field")
    p.add_argument("--t-start", type=float, default=0.0, help="ignore samples before this time [s]")
    p.add_argument("--out", type=Path, help="also write metrics.md/.html into this folder")
    add_allow_incomplete_option(p)
    return _run(_metrics, p, argv)


# --- frequency response -----------------------------------------------------------------
def _freq_response(args: argparse.Namespace) -> int:
    params = load_plant_preset(args.plant)
    grid = load_grid(args.grid, n_frequencies=args.n_frequencies, amplitudes_m=args.amplitudes,
                     currents_a=args.currents)
    progress = not args.no_progress
    open_loop = None if args.no_currents else current_map(params, grid, control_period_s=args.control_period,
                                                          substeps=args.substeps, progress=progress)
    closed_loop = None
    if args.controllers:
        specs = {}
        for name in args.controllers:
            strategy, _, law_params = load_controller_preset(name)
            specs[Path(name).stem] = (strategy, law_params)
        closed_loop = controller_map(params, specs, grid, control_period_s=args.control_period,
                                     substeps=args.substeps, workers=args.workers, progress=progress)
    md, page = frequency_report(args.out, open_loop, closed_loop, grid,
                                title=f"Frequency response of {params.name}")
    print(f"report: {md} and {page}")
    return 0


def freq_response_main(argv: Sequence[str] | None = None) -> int:
    """Run ``suspension_freq_response``: stepped-sine gain maps per current and per controller, and a report.

    Parameters
    ----------
    argv : sequence of str, optional
        ``suspension_freq_response`` arguments (plant, grid, controllers, options); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 once the report is written; 2 for bad input, 130 for Ctrl-C,
        as every tool (:func:`~suspension_common.tool.tool_main`).
    """
    p = argparse.ArgumentParser(prog="suspension_freq_response", description=(
        "Stepped-sine frequency response (gains of zs'', zs, zdef, zt over zr) of a plant preset per constant "
        "current (batched plant) and per controller preset (offline runner), with CSVs, PNG plots and a report."))
    p.add_argument("--plant", default="sedan_mr", help="plant preset name or YAML (default: sedan_mr)")
    p.add_argument("--grid", default=str(DEFAULT_GRID_FILE), help="grid params file (default: %(default)s)")
    p.add_argument("--n-frequencies", type=int, help="override the grid's number of frequencies")
    p.add_argument("--amplitudes", type=float, nargs="+", metavar="M", help="override amplitudes [m]")
    p.add_argument("--currents", type=float, nargs="+", metavar="A", help="override constant currents [A]")
    p.add_argument("--no-currents", action="store_true", help="skip the open-loop (per current) map")
    p.add_argument("--controllers", nargs="*", default=[], metavar="PRESET",
                   help="controller presets (config/controllers names or YAML) for the closed-loop map")
    p.add_argument("--workers", type=int, default=1, help="processes for the closed-loop runs (default 1)")
    p.add_argument("--control-period", type=float, default=0.001, help="control period [s] (default 0.001)")
    p.add_argument("--substeps", type=int, default=10, help="RK4 substeps per control period (default 10)")
    p.add_argument("--out", type=Path, default=Path("frequency_response_report"), help="output folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return _run(_freq_response, p, argv)


# --- scenario matrix --------------------------------------------------------------------
def _matrix(args: argparse.Namespace) -> int:
    scenarios, controllers = load_matrix(args.matrix, args.scenarios, args.controllers)
    results = run_matrix(scenarios, controllers, duration_s=args.duration, save_dir=args.out / "runs",
                         save_format=args.save, progress=not args.no_progress)
    md, page = matrix_report(results, args.out)
    print(f"report: {md} and {page}")
    return 0


def matrix_main(argv: Sequence[str] | None = None) -> int:
    """Run ``suspension_matrix``: controllers x scenarios offline, a table, plots and a report.

    Parameters
    ----------
    argv : sequence of str, optional
        ``suspension_matrix`` arguments (matrix file or scenarios and controllers, options); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 once the report is written; 2 for bad input, 130 for Ctrl-C,
        as every tool (:func:`~suspension_common.tool.tool_main`).
    """
    p = argparse.ArgumentParser(prog="suspension_matrix", description=(
        "Run controllers x scenarios offline and write a table (CSV, Markdown), plots and a report. "
        "Default matrix: MR Test 1 bump, MR Test 2 ISO D, sweeper bumps A/B/C at 5/10/15 km/h."))
    p.add_argument("--matrix", default=str(DEFAULT_MATRIX_FILE), help="matrix params file (default: %(default)s)")
    p.add_argument("--scenarios", nargs="+", metavar="SCENARIO",
                   help="scenario names (config/scenarios) or YAML files, instead of the matrix file's")
    p.add_argument("--controllers", nargs="+", metavar="PRESET", help="controller presets instead of the file's")
    p.add_argument("--duration", type=float, help="cap every scenario's duration [s]")
    p.add_argument("--save", choices=SAVE_FORMATS, default="none",
                   help="save each run: rosbag2 bag or NPZ")
    p.add_argument("--out", type=Path, default=Path("scenario_matrix_report"), help="output folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return _run(_matrix, p, argv)
