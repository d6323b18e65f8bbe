"""The study report: trade-off plots against the passive family, standings, populations.

Written as report.md and report.html (the same blocks) with PNG figures in figures/.
"""
from __future__ import annotations

import re
import tempfile
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..analysis import plots
from ..analysis.metrics import METRIC_INFO
from ..analysis.report import Report
from .design import Study
from .runs import STATUS_OK
from .statistics import POOLED, paired_statistics, standing_significance
from .tradeoff import (COMFORT, END_STOP_SHARE, HOLDING, PLANES, STROKE, classify, passive_families,
                       population_means)
from .vehicle import VehicleStudy, tradeoff_view
from ..analysis.vehicle_metrics import VEHICLE_METRIC_INFO

plt = plots.plt
AXIS = {COMFORT: "Wk-weighted RMS body acceleration [m/s^2]", HOLDING: "RMS dynamic tire load / static [-]",
        STROKE: "stroke usage (peak |z_def| / stroke) [-]"}
#: Axis labels of a vehicle study's trade-off (the objectives of :func:`.vehicle.tradeoff_view`).
VEHICLE_AXIS = {COMFORT: "a_v, ISO 2631-1 8.2.3 (heave Wk, roll and pitch We) [m/s^2]",
                HOLDING: "worst corner: RMS dynamic tire load / static [-]", STROKE: "worst corner: stroke usage [-]"}
#: The laws the MR study compares, reported at their preset values.
FOCUS_LAWS = ("feb", "mix1")


class _Figures:
    """A report's figures as jobs, drawn together at the end: on the study's executor, where its workers are idle.

    A job is a plot function of this module and its arguments, the PNG path last (as every ``plot_*`` takes it).
    Through an executor each is drawn into a scratch folder where it runs and comes back as bytes, so a cluster on
    other machines writes nothing there; the PNG is the same as drawn here.
    """

    def __init__(self):
        self.jobs: list[tuple[Callable, tuple, Path]] = []

    def __call__(self, plot: Callable, *args) -> Path:
        """Queue ``plot(*args)``; returns its PNG path (``args[-1]``), where the figure will be."""
        self.jobs.append((plot, args[:-1], Path(args[-1])))
        return Path(args[-1])

    def draw(self, executor=None) -> None:
        """Draw every queued figure: here (``executor`` None) or by ``executor.map``."""
        if executor is None:
            for plot, args, path in self.jobs:
                plot(*args, path)
            return
        pngs = executor.map(_png, [(plot, args, path.name) for plot, args, path in self.jobs])
        for (_, _, path), png in zip(self.jobs, pngs):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(png)


def _png(job: tuple[Callable, tuple, str]) -> bytes:
    """The PNG bytes of one :class:`_Figures` job, drawn in a scratch folder (a task on any worker)."""
    plot, args, name = job
    with tempfile.TemporaryDirectory() as scratch:
        return plot(*args, Path(scratch) / name).read_bytes()


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower()


def _roads(n: int) -> str:
    return f"{n} road" if n == 1 else f"{n} roads"


def _styles(settings: list[str]) -> dict[str, tuple]:
    markers = "osD^vP*X<>hp"
    colors = plt.get_cmap("tab20").colors
    return {s: (markers[i % len(markers)], colors[i % len(colors)]) for i, s in enumerate(settings)}


#: How each family's member is written beside its point (its ``family_value``).
FAMILY_VALUE_TEXT = {"mr_current": "{:g} A", "linear": "ζ {:g}", "valved": "x{:g}"}
FAMILY_COLORS = {"mr_current": "0.35", "linear": "tab:blue", "valved": "tab:green"}
#: Points closer than this share of both axis spans count as overlapping (one of them would hide the other).
OVERLAP_SHARE = 0.02


def _marker_sizes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Marker size per point, drawn in order: larger by 3 pt for each later point that would cover it."""
    span = [max(np.nanmax(v) - np.nanmin(v), 1e-12) if np.any(np.isfinite(v)) else 1.0 for v in (x, y)]
    near = (np.abs(x[:, None] - x[None, :]) <= OVERLAP_SHARE * span[0]) & \
           (np.abs(y[:, None] - y[None, :]) <= OVERLAP_SHARE * span[1])
    later = np.triu(near, k=1).sum(axis=1)
    return 7.0 + 3.0 * later


def end_stop_note(group: pd.DataFrame) -> str:
    """A warning where more than :data:`.tradeoff.END_STOP_SHARE` of the group's runs touch the end stops, else "".

    Parameters
    ----------
    group : pandas.DataFrame
        Standing of one (plant, road group).

    Returns
    -------
    str
        E.g. "62 % of the runs touch the end stops: stroke usage there compares stop penetrations".
    """
    share = float(np.average(group["end_stop_share"], weights=group["runs"]))
    if share <= END_STOP_SHARE:
        return ""
    return (f"{share:.0%} of the runs touch the end stops (more than {END_STOP_SHARE:.0%}): stroke usage there "
            "compares end-stop penetrations, not stroke used")


def tradeoff_figure(group: pd.DataFrame, title: str, axis: dict = AXIS):
    """Comfort vs road holding and vs stroke usage: each passive family a curve, each setting a point, Pareto fronts.

    Every family member is labelled with its value; settings that would cover one another get
    distinct marker sizes (the later, smaller one drawn on top); the Pareto front of each plane
    is a dashed step line with a ring on each of its points, in the legend however few they are.

    Parameters
    ----------
    group : pandas.DataFrame
        Standing of one (plant, road group) (:func:`.tradeoff.classify`).
    title : str
        Figure title.
    axis : dict, optional
        Objective -> axis label (a vehicle study's: :data:`VEHICLE_AXIS`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (open; :func:`plot_tradeoff` saves and closes it).
    """
    families = passive_families(group)
    active = group[~group["passive"]]
    styles = _styles(list(active["controller"]))
    fig, axes = plt.subplots(1, 2, figsize=(14, 5.6))
    note = end_stop_note(group)
    for ax, (suffix, y) in zip(axes, PLANES.items()):
        for k, (name, f) in enumerate(families.items()):
            color = FAMILY_COLORS.get(name, plt.get_cmap("Dark2").colors[k % 8])
            ax.plot(f[COMFORT], f[y], "-", color=color, lw=1.6, marker=".", ms=6, label=f"passive family {name}")
            text = FAMILY_VALUE_TEXT.get(name, "{:g}")
            for _, m in f.iterrows():
                ax.annotate(text.format(m["family_value"]), (m[COMFORT], m[y]), textcoords="offset points",
                            xytext=(3, 3), fontsize=6, color=color)
        sizes = _marker_sizes(active[COMFORT].to_numpy(dtype=float), active[y].to_numpy(dtype=float))
        for (_, r), ms in zip(active.iterrows(), sizes):
            marker, color = styles[r["controller"]]
            ax.plot(r[COMFORT], r[y], marker, color=color, ms=ms, mec="k", mew=0.5, label=r["controller"],
                    ls="none", zorder=3)
        front = group[group["pareto" + suffix]].sort_values(COMFORT)
        ax.plot(front[COMFORT], front[y], "--o", drawstyle="steps-post", color="crimson", lw=1, mfc="none",
                mec="crimson", ms=15, label="Pareto front (ring: on it; dashed: its steps)", zorder=2)
        ax.set_xlabel(axis[COMFORT])
        ax.set_ylabel(axis[y])
        ax.grid(alpha=0.3)
    if note:
        axes[1].set_title(note, fontsize=8, color="darkred", wrap=True)
    handles = dict(zip(*reversed(axes[0].get_legend_handles_labels())))
    handles.update(dict(zip(*reversed(axes[1].get_legend_handles_labels()))))
    axes[1].legend(handles.values(), handles.keys(), fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(title)
    return fig


def plot_tradeoff(group: pd.DataFrame, title: str, path: Path, axis: dict = AXIS) -> Path:
    """:func:`tradeoff_figure` written as a PNG.

    Parameters
    ----------
    group : pandas.DataFrame
        Standing of one (plant, road group) (:func:`.tradeoff.classify`).
    title : str
        Figure title.
    path : pathlib.Path
        PNG file to write.
    axis : dict, optional
        As in :func:`tradeoff_figure`.

    Returns
    -------
    pathlib.Path
        The trade-off figure.
    """
    return plots._save(tradeoff_figure(group, title, axis), path)


def plot_population(table: pd.DataFrame, plant: str, group: str, metric: str, path: Path) -> Path:
    """Box plots of ``metric`` over the roads of a population, one box per setting, one panel per speed.

    A box pools the roads (seeds) of one speed on one plant variant, never several speeds or
    plants: the road-to-road spread would hide the paired ordering of the settings.

    Parameters
    ----------
    table : pandas.DataFrame
        Results table.
    plant : str
        Plant variant to plot.
    group : str
        Road group (population) to plot.
    metric : str
        Key of :data:`.metrics.METRIC_INFO`.
    path : pathlib.Path
        PNG file to write.

    Returns
    -------
    pathlib.Path
        The box-plot figure.
    """
    rows = table[(table["road_group"] == group) & (table["plant"] == plant)]
    order = list(dict.fromkeys(rows["controller"]))
    speeds = sorted(rows["speed_kph"].unique())
    fig, axes = plt.subplots(len(speeds), 1, figsize=(max(7.0, 0.45 * len(order) + 2), 3.2 * len(speeds) + 1.6),
                             squeeze=False)
    for ax, speed in zip(axes[:, 0], speeds):
        at = rows[rows["speed_kph"] == speed]
        data = [at.loc[at["controller"] == c, metric].to_numpy() for c in order]
        ax.boxplot(data, tick_labels=order)
        ax.set_ylabel(f"{metric} [{METRIC_INFO[metric][0]}]")
        ax.set_title(f"{speed:g} km/h: each box pools {_roads(len(data[0]))} (seeds) of this speed", fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        ax.tick_params(axis="x", labelbottom=ax is axes[-1, 0], rotation=75, labelsize=7)
    fig.suptitle(f"{group} on {plant}: {METRIC_INFO[metric][1]}, one panel per speed")
    return plots._save(fig, path)


def plot_fatigue(means: pd.DataFrame, component: str, path: Path) -> Path:
    """Mean fatigue damage per km per setting, one bar group per road group.

    Parameters
    ----------
    means : pandas.DataFrame
        Population means (:func:`.tradeoff.population_means`).
    component : str
        Stress component name, for the title.
    path : pathlib.Path
        PNG file to write.

    Returns
    -------
    pathlib.Path
        The PNG written (Miner damage per km [1/km], log scale).
    """
    pivot = means.pivot_table(index="controller", columns="road_group", values="fatigue_damage_per_km",
                              sort=False)
    fig, ax = plt.subplots(figsize=(max(8.0, 0.5 * len(pivot) + 3), 4.8))
    x = np.arange(len(pivot))
    width = 0.8 / max(1, len(pivot.columns))
    values = plots.log_axis_values(pivot.to_numpy(dtype=float))
    for j, col in enumerate(pivot.columns):
        ax.bar(x + j * width, values[:, j], width, label=col)
    ax.set_xticks(x + 0.4 - width / 2, pivot.index, rotation=75, fontsize=7)
    positive = plots.set_log_scale(ax, "y", values)
    ax.set_ylabel("Miner damage per km [1/km]")
    ax.set_title(f"{component}: fatigue damage per km (mean over each road group; none where its roads are too "
                 "short for a per-km value)" + ("" if positive else ": no finite positive value to draw"), fontsize=9)
    if positive:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    return plots._save(fig, path)


def focus_statements(standing: pd.DataFrame) -> list[str]:
    """For FEB and Mix-1 at their preset values: beyond the passive curve or not, per group.

    Parameters
    ----------
    standing : pandas.DataFrame
        Standings with the paired readings (:func:`.statistics.standing_significance`).

    Returns
    -------
    list of str
        One Markdown bullet per (law, road group); empty if neither law is in the study.
    """
    lines = []
    for law in FOCUS_LAWS:
        for _, r in standing[standing["controller"] == law].iterrows():
            reading = r["beyond_passive_curve_ci"]
            verdict = {"yes": "lies **beyond** the passive trade-off curve (the paired interval agrees)",
                       "not distinguishable": "lies beyond the passive trade-off curve in the means, but the paired "
                                              "difference is **not distinguishable** from zero",
                       "n/a": "has **no verdict** (a NaN mean, or no passive setting in the group)"}.get(
                reading, "does **not** lie beyond the passive trade-off curve (a passive setting is at least as "
                         "good in both comfort and road holding)")
            stroke = {"yes": "beyond", "not distinguishable": "beyond in the means, not distinguishable"}.get(
                r["beyond_passive_curve_ci_stroke"], "not beyond")
            note = end_stop_note(standing[(standing["plant"] == r["plant"])
                                          & (standing["road_group"] == r["road_group"])])
            lines.append(f"- **{law}** (preset values) on **{r['road_group']}** ({r['plant']}, "
                         f"{_roads(r['runs'])}): {verdict}; nearest passive setting {_nearest(r, '')}; Wk RMS "
                         f"{r[COMFORT]:.3f} m/s^2, tire load ratio {r[HOLDING]:.3f}; comfort vs stroke usage "
                         f"({r[STROKE]:.3f}): {stroke} the passive curve" + (f" ({note})." if note else "."))
    return lines


def _nearest(r: pd.Series, suffix: str) -> str:
    if not r["nearest_passive" + suffix]:
        return "-"
    return f"{r['nearest_passive' + suffix]} ({r['nearest_distance' + suffix]:.3f})"


def _interval(row: pd.Series | None) -> str:
    """A paired comparison as one cell: mean [CI], wins, reading."""
    if row is None or not np.isfinite(row["mean_diff"]):
        return "-" if row is None else f"n/a: {row['reference_setting']}"
    if not np.isfinite(row["ci_low"]):
        return f"{row['mean_diff']:+.4g}, wins {row['win_fraction']:.0%} (no CI: {_roads(int(row['roads']))})"
    return (f"{row['mean_diff']:+.4g} [{row['ci_low']:+.4g}, {row['ci_high']:+.4g}], wins {row['win_fraction']:.0%}, "
            f"{row['verdict']}")


#: The paired comparisons the report's tables show (all of them are in statistics.csv).
SHOWN = {("best", COMFORT, ""): "Wk RMS - best passive", ("best", HOLDING, ""): "tire load - best passive",
         ("envelope", COMFORT, HOLDING): "Wk RMS - envelope at matched tire load",
         ("envelope", COMFORT, STROKE): "Wk RMS - envelope at matched stroke usage"}


def _paired_tables(rep: Report, paired: pd.DataFrame, plant: str, group: str, shown: dict = SHOWN) -> None:
    rows = paired[(paired["plant"] == plant) & (paired["road_group"] == group) & ~paired["passive"]]
    if rows.empty:
        return
    index = rows.set_index(["speed", "controller", "reference", "objective", "matched"])
    pooled = rows[rows["speed"] == POOLED]
    best = {objective: pooled.loc[(pooled["reference"] == "best") & (pooled["objective"] == objective),
                                  "reference_setting"].iloc[0] for objective in (COMFORT, HOLDING)}
    header = ["setting"] + [f"{text} ({best[key[1]]})" if key[0] == "best" else text for key, text in shown.items()]
    header.insert(4, "envelope reference (tire load)")
    header.append("envelope reference (stroke)")
    table = []
    for law in dict.fromkeys(pooled["controller"]):
        cells = [_interval(index.loc[(POOLED, law, *key)]) for key in shown]
        refs = [index.loc[(POOLED, law, "envelope", COMFORT, y), "reference_setting"] for y in (HOLDING, STROKE)]
        table.append([law, *cells[:3], refs[0], cells[3], refs[1]])
    rep.paragraph(f"Paired differences over {_roads(int(pooled['roads'].iloc[0]))} (setting minus reference, per road; "
                  "negative is better): mean [95 % bootstrap CI], share of roads won, reading.")
    rep.table(header, table)
    speeds = [s for s in dict.fromkeys(rows["speed"]) if s != POOLED]
    if speeds:
        key = ("envelope", COMFORT, HOLDING)
        rep.paragraph(f"Per speed, {shown[key]} (each speed's roads alone, its own envelope):")
        rep.table(["setting"] + speeds, [[law] + [_interval(index.loc[(s, law, *key)]) for s in speeds]
                                         for law in dict.fromkeys(pooled["controller"])])


#: Headers of the three objectives in a quarter-car standing table (a vehicle's: :data:`VEHICLE_OBJECTIVE_HEADERS`).
OBJECTIVE_HEADERS = ("Wk RMS [m/s^2]", "tire load ratio", "stroke usage")


def _standing_table(g: pd.DataFrame, objectives: tuple = OBJECTIVE_HEADERS,
                    extra: tuple = ()) -> tuple[list[str], list[list]]:
    """Header and rows of a group's standing table: every setting, laws first, then each passive member.

    ``objectives``: the headers of comfort, road holding and stroke usage; ``extra``: metrics of
    ``g`` shown after them (a vehicle's body modes).
    """
    yes = {True: "yes", False: "no"}
    zeta = ["zeta_eq"] if "zeta_eq" in g.columns else []
    event = ["fatigue_damage_per_event"] if "fatigue_damage_per_event" in g.columns else []
    header = ["setting", "family", "value", *zeta, *objectives, *extra,
              "runs on end stops", "damage/km", *(["damage/event"] if event else []), "beyond passive curve",
              "dominates every passive", "nearest passive (rel. distance)", "Pareto",
              "beyond passive curve (comfort vs stroke)", "dominates every passive (comfort vs stroke)",
              "nearest passive (comfort vs stroke)"]
    rows = [[r["controller"], r["family"] or "law", r["family_value"] if r["passive"] else "", *r[zeta],
             r[COMFORT], r[HOLDING], r[STROKE], *r[list(extra)], f"{r['end_stop_share']:.0%}",
             r["fatigue_damage_per_km"], *r[event],
             r["beyond_passive_curve_ci"], r["dominates_every_passive_ci"], _nearest(r, ""), yes[r["pareto"]],
             r["beyond_passive_curve_ci_stroke"], r["dominates_every_passive_ci_stroke"], _nearest(r, "_stroke")]
            for _, r in pd.concat([g[~g["passive"]], g[g["passive"]]]).iterrows()]
    return header, rows


def report_tables(table: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The two tables a report is made from.

    Parameters
    ----------
    table : pandas.DataFrame
        A study's results table.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        Standings with their paired readings (:func:`.statistics.standing_significance` of
        :func:`.tradeoff.classify`) and the paired statistics (:func:`.statistics.paired_statistics`).
    """
    paired = paired_statistics(table)
    return standing_significance(classify(population_means(table)), paired), paired


def write_report(study: Study, table: pd.DataFrame, out_dir: str | Path, executor=None) -> Path:
    """Write the study report: trade-off plots, standings and paired statistics per group, populations, fatigue.

    Parameters
    ----------
    study : Study
        The study (design, description, stress settings).
    table : pandas.DataFrame
        Its results table.
    out_dir : str or pathlib.Path
        Output folder: ``report.md``, ``report.html``, ``statistics.csv`` (every paired comparison)
        and ``figures/``.
    executor : InProcessExecutor or DaskExecutor, optional
        Where the report's figures are drawn (:func:`.execution.open_executor`, the study's own);
        None: here. The files are the same either way.

    Returns
    -------
    pathlib.Path
        The Markdown report (the HTML lies beside it). Failed runs (``status`` not ``ok``) are listed
        in their own section and take no part in any mean, verdict, statistic or figure.
    """
    out = Path(out_dir)
    figures = out / "figures"
    ok = table["status"] == STATUS_OK if "status" in table.columns else pd.Series(True, index=table.index)
    failed, table = table[~ok], table[ok]
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(study, VehicleStudy):
        return _write_vehicle_report(study, failed, table, out, executor)
    rep, standing, paired = _opening(f"Study {study.name}: controllers against the passive families", failed, table,
                                     out, report_tables)
    if standing is None:
        return rep.write(out, "report")[0]
    figure = _Figures()
    plants = ", ".join(dict.fromkeys(table["plant"]))
    roads_per_group = table.groupby("road_group", sort=False)["road"].nunique()
    groups = ", ".join(f"{g} ({_roads(n)})" for g, n in roads_per_group.items())
    families = ", ".join(f for f in dict.fromkeys(standing.loc[standing["passive"], "family"])) or "none"
    rep.paragraph(f"{len(table)} runs ({study.design} design): {table['controller'].nunique()} controller settings "
                  f"x {table['plant'].nunique()} plant variant(s) ({plants}) x roads: {groups}. Passive families: "
                  f"{families}. {study.description} Stress: component '{study.stress.component}', "
                  f"{study.stress.mode}. Every number below is a mean over the roads of its group; results.parquet / "
                  "results.csv hold every run, statistics.csv every paired comparison.")
    rep.paragraph("Both objectives are lower-is-better. Each passive family is drawn as its own curve in the order of "
                  "its setting (current, damping ratio, force scale), every member labelled. *Beyond the passive "
                  "curve*: no point of any family's curve is at least as good in both comfort and road holding. "
                  "*Dominates every passive setting*: at least as good as every member of every family in both, "
                  "better in one. *Nearest passive*: the member closest in objectives relative to the group's best "
                  "passive value of each (0.05: about 5 % away). *Pareto*: on the front of all settings of the "
                  "group. A verdict of the means reads *yes* only where the paired 95 % bootstrap interval agrees "
                  "(the roads resampled, each setting compared road by road with the best passive setting or with "
                  "the envelope at its matched road holding), else *not distinguishable*; *n/a*: a NaN mean, or no "
                  "passive setting. Where a firmer passive damper costs both comfort and road holding, the passive "
                  "trade-off is comfort against stroke usage, so the same questions are asked in that plane; where "
                  f"more than {END_STOP_SHARE:.0%} of a group's runs touch the end stops, that plane says so.")
    rep.heading("FEB and Mix-1 at their preset values")
    statements = focus_statements(standing)
    rep.paragraph("\n".join(statements) if statements else "(neither feb nor mix1 is among this study's presets)")
    for (plant, group), g in standing.groupby(["plant", "road_group"], sort=False):
        rep.heading(f"{group} — {plant}")
        note = end_stop_note(g)
        rep.image(figure(plot_tradeoff, g, f"{group} ({plant}): {_roads(g['runs'].iloc[0])} per setting",
                         figures / f"tradeoff_{_slug(plant)}_{_slug(group)}.png"),
                  f"{group}: comfort vs road holding (left) and vs stroke usage (right), Pareto fronts dashed")
        rep.table(*_standing_table(g))
        active = g[~g["passive"]]
        rep.paragraph("; ".join(f"{text}: {', '.join(active.loc[active[column] == value, 'controller']) or 'none'}"
                                for text, column, value in (
                                    ("Beyond the passive curve", "beyond_passive_curve_ci", "yes"),
                                    ("beyond in the means but not distinguishable", "beyond_passive_curve_ci",
                                     "not distinguishable"),
                                    ("dominating every passive setting", "dominates_every_passive_ci", "yes"),
                                    ("beyond in comfort vs stroke", "beyond_passive_curve_ci_stroke", "yes")))
                      + (f". Comfort vs stroke: {note}." if note else "."))
        _paired_tables(rep, paired, plant, group)
    populations = [(p, g) for (p, g), n in table.groupby(["plant", "road_group"], sort=False)["road"].nunique().items()
                   if n > 1]
    if populations:
        rep.heading("Distributions over the road populations")
        for plant, group in populations:
            for metric in (COMFORT, HOLDING):
                rep.image(figure(plot_population, table, plant, group, metric,
                                 figures / f"box_{_slug(plant)}_{_slug(group)}_{metric}.png"),
                          f"{group} on {plant}: {METRIC_INFO[metric][1]}, one box per setting and speed")
    rep.heading("Fatigue")
    rep.image(figure(plot_fatigue, standing, study.stress.component, figures / "fatigue_damage_per_km.png"),
              f"{study.stress.component}: Miner damage per km, mean per road group")
    rep.heading("Columns of results.parquet")
    rep.table(["metric", "unit", "meaning"], [[m, u, d] for m, (u, d) in METRIC_INFO.items()])
    figure.draw(executor)
    return rep.write(out, "report")[0]


def _opening(title: str, failed: pd.DataFrame, table: pd.DataFrame, out: Path, tables) -> tuple:
    """``(report, standing, paired)``: a report's opening and the tables it is made of.

    The report titled ``title`` with its "Failed runs" section where some run failed, then the
    "What ran" heading; ``tables(table)`` with statistics.csv written. Standing and paired are
    None, the report saying so, where no run gave results.
    """
    rep = Report(title)
    if not failed.empty:
        rep.heading("Failed runs")
        rep.paragraph(f"{len(failed)} of {len(failed) + len(table)} runs stopped with an error and are left out of "
                      "every mean, verdict, statistic and figure below (rows with status 'failed' in results.parquet):")
        rep.table(["controller", "plant", "road", "error"],
                  failed[["controller", "plant", "road", "error"]].values.tolist())
    if table.empty:
        rep.paragraph("No run gave results: nothing to compare.")
        pd.DataFrame().to_csv(out / "statistics.csv", index=False)
        return rep, None, None
    standing, paired = tables(table)
    paired.to_csv(out / "statistics.csv", index=False)
    rep.heading("What ran")
    return rep, standing, paired


#: The paired comparisons a vehicle report shows (the objectives of :func:`.vehicle.tradeoff_view`).
VEHICLE_SHOWN = {("best", COMFORT, ""): "a_v - best passive", ("best", HOLDING, ""): "worst-corner tire load - best "
                 "passive", ("envelope", COMFORT, HOLDING): "a_v - envelope at matched worst-corner tire load",
                 ("envelope", COMFORT, STROKE): "a_v - envelope at matched worst-corner stroke usage"}
#: Vehicle metrics shown beside the trade-off objectives, as population means.
VEHICLE_SHOWN_METRICS = ("heave_a_w_rms_mps2", "pitch_a_w_rms_radps2", "roll_a_w_rms_radps2", "roll_peak_rad",
                         "lateral_transfer_peak_n")
VEHICLE_OBJECTIVE_HEADERS = ("a_v [m/s^2]", "worst tire load ratio", "worst stroke usage")


def vehicle_report_tables(table: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`report_tables` of a vehicle results table (:func:`.vehicle.tradeoff_view`).

    The means of :data:`VEHICLE_SHOWN_METRICS` are joined to the standings.
    """
    standing, paired = report_tables(tradeoff_view(table))
    keys = ["plant", "road_group", "controller"]
    extra = table.groupby(keys, sort=False)[list(VEHICLE_SHOWN_METRICS)].mean().reset_index()
    return standing.merge(extra, on=keys, how="left"), paired


def _write_vehicle_report(study: VehicleStudy, failed: pd.DataFrame, table: pd.DataFrame, out: Path,
                          executor=None) -> Path:
    """The report of a vehicle study: per group the standing against the passive families, paired tables, fatigue."""
    rep, standing, paired = _opening(f"Vehicle study {study.name}: vehicle laws against the passive families", failed,
                                     table, out, vehicle_report_tables)
    if standing is None:
        return rep.write(out, "report")[0]
    figure = _Figures()
    roads = table.groupby("road_group", sort=False)["road"].nunique()
    groups = ", ".join(f"{g} ({_roads(n)})" for g, n in roads.items())
    families = ", ".join(f for f in dict.fromkeys(standing.loc[standing["passive"], "family"])) or "none"
    rep.paragraph(f"{len(table)} vehicle runs: {table['controller'].nunique()} controller settings x "
                  f"{table['plant'].nunique()} vehicle(s) ({', '.join(dict.fromkeys(table['plant']))}) x roads: "
                  f"{groups}. Passive families at all four corners: {families}. {study.description} Comfort is a_v "
                  "(ISO 2631-1 8.2.3: heave Wk with roll and pitch We at the seat factors), road holding the worst "
                  "corner's RMS dynamic tire load / static load, stroke usage the worst corner's. Stress: component "
                  f"'{study.stress.component}', {study.stress.mode}, at each corner from its strut forces; the "
                  "columns here are the worst corner's (results.parquet has every corner's). The verdicts and "
                  "paired statistics are those of the quarter-car studies (docs/studies.md), on these objectives.")
    for (plant, group), g in standing.groupby(["plant", "road_group"], sort=False):
        rep.heading(f"{group} — {plant}")
        rep.image(figure(partial(plot_tradeoff, axis=VEHICLE_AXIS), g,
                         f"{group} ({plant}): {_roads(g['runs'].iloc[0])} per setting",
                         out / "figures" / f"tradeoff_{_slug(plant)}_{_slug(group)}.png"),
                  f"{group}: a_v vs worst-corner road holding (left) and vs worst-corner stroke usage (right)")
        rep.table(*_standing_table(g, VEHICLE_OBJECTIVE_HEADERS, VEHICLE_SHOWN_METRICS))
        _paired_tables(rep, paired, plant, group, VEHICLE_SHOWN)
    rep.heading("Fatigue")
    rep.image(figure(plot_fatigue, standing, study.stress.component, out / "figures" / "fatigue_damage_per_km.png"),
              f"{study.stress.component}: Miner damage per km of the worst corner, mean per road group")
    rep.heading("Columns of results.parquet")
    rep.table(["metric", "unit", "meaning"], [*([m, u, d] for m, (u, d) in VEHICLE_METRIC_INFO.items()),
                                              ["stress_worst_corner", "-", "corner of the lowest yield safety factor"],
                                              ["<corner>_<stress column>", "as the column", "that corner's critical "
                                               "point (fl, fr, rl, rr); the stress columns are the worst corner's"]])
    figure.draw(executor)
    return rep.write(out, "report")[0]
