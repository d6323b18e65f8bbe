"""The study report: trade-off plots against the passive family, standings, populations.

Written as report.md and report.html (the same blocks) with PNG figures in figures/.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis import plots
from ..analysis.metrics import METRIC_INFO
from ..analysis.report import Report
from .design import Study
from .tradeoff import COMFORT, HOLDING, STROKE, classify, population_means

plt = plots.plt
AXIS = {COMFORT: "Wk-weighted RMS body acceleration [m/s^2]", HOLDING: "RMS dynamic tire load / static [-]",
        STROKE: "stroke usage (peak |z_def| / stroke) [-]"}
#: The laws the MR study compares, reported at their preset values.
FOCUS_LAWS = ("feb", "mix1")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower()


def _roads(n: int) -> str:
    return f"{n} road" if n == 1 else f"{n} roads"


def _styles(settings: list[str]) -> dict[str, tuple]:
    markers = "osD^vP*X<>hp"
    colors = plt.get_cmap("tab20").colors
    return {s: (markers[i % len(markers)], colors[i % len(colors)]) for i, s in enumerate(settings)}


def plot_tradeoff(group: pd.DataFrame, title: str, path: Path) -> Path:
    """Comfort vs road holding and vs stroke usage: the passive curve, each setting a point, the Pareto front dashed.

    Parameters
    ----------
    group : pandas.DataFrame
        Standing of one (plant, road group) (:func:`.tradeoff.classify`).
    title : str
        Figure title.
    path : pathlib.Path
        PNG file to write.

    Returns
    -------
    pathlib.Path
        The trade-off figure.
    """
    passive = group[group["strategy"] == "constant"].sort_values("current_a")
    active = group[group["strategy"] != "constant"]
    styles = _styles(list(active["controller"]))
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    for ax, y in zip(axes, (HOLDING, STROKE)):
        if len(passive):
            ax.plot(passive[COMFORT], passive[y], "-", color="0.4", lw=1.6, marker=".", label="passive family")
            for end in (passive.iloc[0], passive.iloc[-1]):
                ax.annotate(f"{end['current_a']:g} A", (end[COMFORT], end[y]), textcoords="offset points",
                            xytext=(4, 4), fontsize=8, color="0.3")
        for _, r in active.iterrows():
            marker, color = styles[r["controller"]]
            ax.plot(r[COMFORT], r[y], marker, color=color, ms=8 if "(tuned)" not in r["controller"] else 13,
                    mec="k", mew=0.5, label=r["controller"], ls="none")
        ax.set_xlabel(AXIS[COMFORT])
        ax.set_ylabel(AXIS[y])
        ax.grid(alpha=0.3)
    front = group[group["pareto"]].sort_values(COMFORT)
    axes[0].step(front[COMFORT], front[HOLDING], "--", where="post", color="crimson", lw=1, label="Pareto front")
    axes[0].plot(front[COMFORT], front[HOLDING], "o", mfc="none", mec="crimson", ms=13, ls="none")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(title)
    return plots._save(fig, path)


def plot_population(table: pd.DataFrame, group: str, metric: str, path: Path) -> Path:
    """Box plots of ``metric`` over the roads of a population, one box per setting.

    Parameters
    ----------
    table : pandas.DataFrame
        Results table.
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
    rows = table[table["road_group"] == group]
    order = list(dict.fromkeys(rows["controller"]))
    data = [rows.loc[rows["controller"] == c, metric].to_numpy() for c in order]
    fig, ax = plt.subplots(figsize=(max(7.0, 0.45 * len(order) + 2), 4.8))
    ax.boxplot(data, tick_labels=order)
    ax.set_ylabel(f"{metric} [{METRIC_INFO[metric][0]}]")
    ax.set_title(f"{group}: {METRIC_INFO[metric][1]} over {len(data[0])} roads per setting")
    ax.tick_params(axis="x", rotation=75, labelsize=7)
    ax.grid(alpha=0.3, axis="y")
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
    for j, col in enumerate(pivot.columns):
        ax.bar(x + j * width, pivot[col].to_numpy(), width, label=col)
    ax.set_xticks(x + 0.4 - width / 2, pivot.index, rotation=75, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("Miner damage per km [1/km]")
    ax.set_title(f"{component}: fatigue damage per km (mean over each road group)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    return plots._save(fig, path)


def focus_statements(standing: pd.DataFrame) -> list[str]:
    """For FEB and Mix-1 at their preset values: beyond the passive curve or not, per group.

    Parameters
    ----------
    standing : pandas.DataFrame
        Standings (:func:`.tradeoff.classify`).

    Returns
    -------
    list of str
        One Markdown bullet per (law, road group); empty if neither law is in the study.
    """
    lines = []
    for law in FOCUS_LAWS:
        rows = standing[standing["controller"] == law]
        for _, r in rows.iterrows():
            verdict = ("lies **beyond** the passive trade-off curve" if r["beyond_passive_curve"]
                       else "does **not** lie beyond the passive trade-off curve (a passive setting is at least "
                            "as good in both comfort and road holding)")
            stroke = "beyond" if r["beyond_passive_curve_stroke"] else "not beyond"
            lines.append(f"- **{law}** (preset values) on **{r['road_group']}** ({r['plant']}, "
                         f"{_roads(r['runs'])}): {verdict}; Wk RMS {r[COMFORT]:.3f} m/s^2, tire load ratio "
                         f"{r[HOLDING]:.3f}; comfort vs stroke usage ({r[STROKE]:.3f}): {stroke} the passive curve.")
    return lines


def write_report(study: Study, table: pd.DataFrame, out_dir: str | Path) -> Path:
    """Write the study report: trade-off plots and standings per group, populations, fatigue.

    Parameters
    ----------
    study : Study
        The study (design, description, stress settings).
    table : pandas.DataFrame
        Its results table.
    out_dir : str or pathlib.Path
        Output folder: ``report.md``, ``report.html`` and ``figures/``.

    Returns
    -------
    pathlib.Path
        The Markdown report (the HTML lies beside it).
    """
    out = Path(out_dir)
    figures = out / "figures"
    means = population_means(table)
    standing = classify(means)
    rep = Report(f"Study {study.name}: controllers against the passive family")
    rep.heading("What ran")
    plants = ", ".join(dict.fromkeys(table["plant"]))
    roads_per_group = table.groupby("road_group", sort=False)["road"].nunique()
    groups = ", ".join(f"{g} ({_roads(n)})" for g, n in roads_per_group.items())
    rep.paragraph(f"{len(table)} runs ({study.design} design): {table['controller'].nunique()} controller settings "
                  f"x {table['plant'].nunique()} plant variant(s) ({plants}) x roads: {groups}. "
                  f"{study.description} Stress: component '{study.stress.component}', {study.stress.mode}. "
                  "Every number below is a mean over the roads of its group; results.parquet / results.csv hold "
                  "every run.")
    rep.paragraph("Both objectives are lower-is-better. The passive family (constant currents) is drawn as a curve "
                  "in current order. *Beyond the passive curve*: no point of that curve is at least as good in both "
                  "comfort and road holding. *Dominates every passive setting*: at least as good as each passive "
                  "setting in both, better in one. *Pareto*: on the front of all settings of the group. Where a "
                  "firmer passive damper costs both comfort and road holding (the sedan_mr case: its 0 A is "
                  "already at about 0.75 of critical), the passive trade-off is comfort against stroke usage, so "
                  "the last column asks the same question in that plane.")
    rep.heading("FEB and Mix-1 at their preset values")
    statements = focus_statements(standing)
    rep.paragraph("\n".join(statements) if statements else "(neither feb nor mix1 is among this study's presets)")
    for (plant, group), g in standing.groupby(["plant", "road_group"], sort=False):
        rep.heading(f"{group} — {plant}")
        rep.image(plot_tradeoff(g, f"{group} ({plant}): {_roads(g['runs'].iloc[0])} per setting",
                                figures / f"tradeoff_{_slug(plant)}_{_slug(group)}.png"),
                  f"{group}: comfort vs road holding (left, Pareto front dashed) and vs stroke usage (right)")
        active = g[g["strategy"] != "constant"]
        yes = {True: "yes", False: "no"}
        rows = [[r["controller"], r[COMFORT], r[HOLDING], r[STROKE], r["fatigue_damage_per_km"],
                 yes[r["beyond_passive_curve"]], yes[r["dominates_every_passive"]], yes[r["pareto"]],
                 yes[r["beyond_passive_curve_stroke"]]] for _, r in active.iterrows()]
        rows += [[r["controller"], r[COMFORT], r[HOLDING], r[STROKE], r["fatigue_damage_per_km"], "-", "-",
                  yes[r["pareto"]], "-"] for _, r in g[g["strategy"] == "constant"].iterrows()]
        rep.table(["setting", "Wk RMS [m/s^2]", "tire load ratio", "stroke usage", "damage/km",
                   "beyond passive curve", "dominates every passive", "Pareto",
                   "beyond passive curve (comfort vs stroke)"], rows)
        beyond = list(active.loc[active["beyond_passive_curve"], "controller"])
        rep.paragraph(f"Beyond the passive curve: {', '.join(beyond) if beyond else 'none'}. "
                      f"Not beyond: {', '.join(c for c in active['controller'] if c not in beyond) or 'none'}. "
                      f"Dominating every passive setting: "
                      f"{', '.join(active.loc[active['dominates_every_passive'], 'controller']) or 'none'}.")
    populations = [g for g, n in roads_per_group.items() if n > 1]
    if populations:
        rep.heading("Distributions over the road populations")
        for group in populations:
            for metric in (COMFORT, HOLDING):
                rep.image(plot_population(table, group, metric, figures / f"box_{_slug(group)}_{metric}.png"),
                          f"{group}: {METRIC_INFO[metric][1]}, one box per setting over the population's roads")
    rep.heading("Fatigue")
    rep.image(plot_fatigue(means, study.stress.component, figures / "fatigue_damage_per_km.png"),
              f"{study.stress.component}: Miner damage per km, mean per road group")
    rep.heading("Columns of results.parquet")
    rep.table(["metric", "unit", "meaning"], [[m, u, d] for m, (u, d) in METRIC_INFO.items()])
    return rep.write(out, "report")[0]
