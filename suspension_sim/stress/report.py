"""Comparison report of component stresses for several recorded runs (one per controller).

Command line: ``python -m suspension_sim.stress.report --help``. Writes report.md with
a comparison table, per-point tables and PNG plots (matplotlib, Agg) into --out.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..bag.completeness import add_allow_incomplete_option, require_complete
from suspension_common.tool import tool_main
from ..vehicle.params import load_vehicle_preset
from .component import ComponentModel, load_component
from .corners import analyse_corners, is_vehicle_history
from .history import load_history
from .postprocess import (MODES, PER_KM_CYCLE_FRACTION, PER_KM_MIN_CYCLES, PER_KM_MIN_DISTANCE_KM, StressResult,
                          analyse)

MPA = 1e-6


def compare_runs(component: ComponentModel, runs: Mapping[str, Mapping[str, np.ndarray]],
                 mode: str = "quasi_static") -> dict[str, StressResult]:
    """:func:`analyse` every run (name -> recorded history) in the same ``mode``."""
    return {name: analyse(component, history, mode) for name, history in runs.items()}


def _fmt(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if math.isinf(x):
        return "inf"
    return f"{x:.{digits}g}"


def _critical_point(results: Mapping[str, StressResult]) -> str:
    """The point with the highest peak von Mises over all runs."""
    best = max((p for r in results.values() for p in r.points), key=lambda p: p.peak_von_mises_pa)
    return best.name


def write_report(component: ComponentModel, results: Mapping[str, StressResult], out_dir: str | Path,
                 warnings: Sequence[str] = ()) -> Path:
    """Write the stress report (Markdown and figures) of the runs into ``out_dir``; returns the Markdown path."""
    import matplotlib  # matplotlib (~0.4 s) only when figures are drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # after choosing the Agg backend

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mat, sn = component.material, component.sn_curve
    crit = _critical_point(results)
    mode = next(iter(results.values())).mode
    lines = [
        f"# Component stress report: {component.name}",
        "",
        f"Analysis: {mode.replace('_', '-')}. Material: {mat.name} ({mat.description}), yield "
        f"{mat.yield_pa * MPA:.0f} MPa, ultimate {mat.ultimate_pa * MPA:.0f} MPa. "
        f"S-N (Basquin): S_a = {sn.A_pa * MPA:.4g} MPa N^{sn.b:.4f}, endurance {sn.endurance_pa * MPA:.4g} MPa "
        f"at {sn.endurance_cycles:.3g} cycles, mean-stress correction {sn.mean_stress}, "
        f"below endurance: {sn.below_endurance}.",
        "",
        *(f"**Warning: {text}.** Its stresses and damage cover only what was recorded.\n" for text in warnings),
        "Stresses include the static preload; DLF = peak / static von Mises; safety factors = limit / peak "
        "von Mises; damage by rainflow (ASTM E1049) and Miner's rule on the signed von Mises stress.",
        "",
        f"Damage is per event (the whole run) always. Damage per km and life are given only where a run stands "
        f"for a road: it covers at least {PER_KM_MIN_DISTANCE_KM * 1e3:.0f} m and the point sees at least "
        f"{PER_KM_MIN_CYCLES:.0f} load cycles (rainflow cycles of {PER_KM_CYCLE_FRACTION:.0%} or more of its "
        "largest range); a shorter run, or one whose damage a few events carry (a bump), is not scaled to a "
        "kilometre (n/a). The column *basis* says which.",
        "",
        f"## Comparison at the critical point `{crit}`",
        "",
        "| run | peak von Mises [MPa] | static [MPa] | DLF | SF yield | SF ultimate "
        "| damage / event | damage / km | life [km] | basis |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        p = next(q for q in r.points if q.name == crit)
        lines.append(f"| {name} | {p.peak_von_mises_pa * MPA:.2f} | {p.static_von_mises_pa * MPA:.2f} | "
                     f"{_fmt(p.dynamic_load_factor, 4)} | {_fmt(p.safety_factor_yield)} | "
                     f"{_fmt(p.safety_factor_ultimate)} | {_fmt(p.damage)} | {_fmt(p.damage_per_km)} | "
                     f"{_fmt(p.life_km)} | {p.damage_basis} ({_fmt(r.distance_km * 1e3)} m, "
                     f"{p.load_cycles:g} load cycles) |")
    lines += ["", "![von Mises history at the critical point](von_mises_history.png)", "",
              "![peak von Mises per point](peak_von_mises.png)", "", "## All recovery points", ""]
    for name, r in results.items():
        lines += [f"### {name} ({(r.t_s[-1] - r.t_s[0]):.3g} s, {_fmt(r.distance_km)} km)", "",
                  "| point | peak von Mises [MPa] | DLF | SF yield | SF ultimate | damage / event | life [km] "
                  "| basis |",
                  "|---|---|---|---|---|---|---|---|"]
        lines += [f"| {p.name} | {p.peak_von_mises_pa * MPA:.2f} | {_fmt(p.dynamic_load_factor, 4)} | "
                  f"{_fmt(p.safety_factor_yield)} | {_fmt(p.safety_factor_ultimate)} | {_fmt(p.damage)} | "
                  f"{_fmt(p.life_km)} | {p.damage_basis} |" for p in r.points]
        lines.append("")

    fig, ax = plt.subplots(figsize=(8, 4))
    for name, r in results.items():
        j = r.point_names.index(crit)
        ax.plot(r.t_s, r.stresses["von_mises"][:, j] * MPA, lw=0.8, label=name)
    ax.axhline(mat.yield_pa * MPA, color="r", ls="--", lw=0.8, label="yield")
    ax.set(xlabel="t [s]", ylabel="von Mises [MPa]", title=f"{component.name}: {crit}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "von_mises_history.png", dpi=110)
    plt.close(fig)

    names = next(iter(results.values())).point_names
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / len(results)
    for k, (name, r) in enumerate(results.items()):
        ax.bar(np.arange(len(names)) + k * width, [p.peak_von_mises_pa * MPA for p in r.points], width, label=name)
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, rotation=20, ha="right")
    ax.set(ylabel="peak von Mises [MPa]", title=f"{component.name}: peak stress per point")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "peak_von_mises.png", dpi=110)
    plt.close(fig)

    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _parse_run(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"--run {text!r} is not NAME=PATH (e.g. feb=runs/feb.npz)")
    return name, path


@tool_main("suspension_stress_report")
def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``suspension_stress_report``: stresses and fatigue of a component for recorded runs."""
    ap = argparse.ArgumentParser(
        prog="suspension_stress_report",
        description="Apply recorded suspension forces to a component FE model and compare runs "
                    "(peak von Mises, safety factors, dynamic load factor, rainflow/Miner fatigue).")
    ap.add_argument("component", help="component model name in config/fe/ (e.g. lower_a_arm, "
                    "sweeper_frame_member) or a path to its YAML")
    ap.add_argument("--run", action="append", type=_parse_run, required=True, metavar="NAME=PATH",
                    help="a recorded run: .npz or .csv with SuspensionState field columns, or a bag "
                         "directory / .mcap (a vehicle bag: one row per corner, NAME FL ... NAME RR); repeat once "
                         "per controller")
    ap.add_argument("--mode", choices=MODES, default="quasi_static",
                    help="quasi_static: influence coefficients (fast); transient: Newmark on the component")
    ap.add_argument("--material", help="override the component's material (a key of config/materials.yaml)")
    ap.add_argument("--out", default="stress_report", help="output folder (default: %(default)s)")
    add_allow_incomplete_option(ap)
    args = ap.parse_args(argv)
    component = load_component(args.component, material=args.material)
    results, warnings = {}, []
    for name, path in args.run:
        verdict = require_complete(path, args.allow_incomplete)
        if not verdict.complete:
            print(f"warning: {verdict.text()}", file=sys.stderr)
            warnings.append(verdict.text())
        history = load_history(path)
        if is_vehicle_history(history):    # a vehicle bag: the part at each corner, one row per corner
            car = load_vehicle_preset(str(history["plant"][0]))
            results.update({verdict.mark(f"{name} {c.upper()}"): r
                            for c, r in analyse_corners(component, history, car, args.mode).items()})
        else:
            results[verdict.mark(name)] = analyse(component, history, args.mode)
    path = write_report(component, results, args.out, warnings)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
