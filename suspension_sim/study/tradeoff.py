"""Comfort vs road holding: population means, the passive trade-off curve, Pareto fronts.

Both objectives are "lower is better" (Wk-weighted RMS body acceleration; RMS dynamic
tire load / static load). The passive family is a curve: its constant-current settings
joined in current order, as the damper moves continuously between them. A setting lies
*beyond the passive curve* when no point of that polyline is at least as good in both
objectives; it *dominates every passive setting* when it is at least as good as each
passive setting in both and better in one (a much stronger claim, rarely true: the
passive family spans the trade-off from soft to firm).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

COMFORT, HOLDING, STROKE = "a_w_rms_mps2", "tire_load_rms_ratio", "stroke_usage"
#: Metrics averaged over a road population for the trade-off tables and plots.
SUMMARY = (COMFORT, HOLDING, STROKE, "a_s_peak_mps2", "lift_off_time_s", "peak_von_mises_pa",
           "safety_factor_yield", "fatigue_damage_per_km")


def population_means(table: pd.DataFrame) -> pd.DataFrame:
    """Mean of :data:`SUMMARY` per (plant, road group, controller setting), with the run count.

    Parameters
    ----------
    table : pandas.DataFrame
        Results table (:func:`.store.load_results`).

    Returns
    -------
    pandas.DataFrame
        One row per (plant, road_group, controller), settings in study order: the means (units of
        the metrics), ``runs``, ``strategy`` and ``current_a``.
    """
    keys = ["plant", "road_group", "controller"]
    grouped = table.groupby(keys, sort=False)
    means = grouped[list(SUMMARY)].mean()
    means["runs"] = grouped.size()
    first = grouped[["strategy", "current_a", "run_index"]].first()
    return means.join(first).reset_index().sort_values("run_index").drop(columns="run_index")


def pareto_mask(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """True for points that no other point dominates (<= in both, < in one).

    Parameters
    ----------
    x, y : numpy.ndarray
        The two lower-is-better objectives, one value per point.

    Returns
    -------
    numpy.ndarray
        Boolean mask of the Pareto front (equal points are all on it).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    le = (x[:, None] <= x[None, :]) & (y[:, None] <= y[None, :])
    lt = (x[:, None] < x[None, :]) | (y[:, None] < y[None, :])
    dominated = np.any(le & lt, axis=0)
    return ~dominated


def weakly_dominated_by_polyline(px: float, py: float, cx: np.ndarray, cy: np.ndarray) -> bool:
    """Whether some point of the polyline (cx, cy) is <= (px, py) in both coordinates.

    Parameters
    ----------
    px, py : float
        The point.
    cx, cy : numpy.ndarray
        Vertices of the polyline, in order (segments between them count, not only the vertices).

    Returns
    -------
    bool
        True if a vertex or a point on a segment is at least as good in both coordinates.
    """
    cx, cy = np.asarray(cx, dtype=float), np.asarray(cy, dtype=float)
    if np.any((cx <= px) & (cy <= py)):
        return True
    for ax, ay, bx, by in zip(cx[:-1], cy[:-1], cx[1:], cy[1:]):
        lo, hi = 0.0, 1.0       # s in [0, 1] with a + s (b - a) <= p in each coordinate
        for a, b, p in ((ax, bx, px), (ay, by, py)):
            d = b - a
            if d == 0.0:
                if a > p:
                    lo, hi = 1.0, 0.0
            elif d > 0.0:
                hi = min(hi, (p - a) / d)
            else:
                lo = max(lo, (p - a) / d)
        if lo <= hi:
            return True
    return False


def classify(means: pd.DataFrame) -> pd.DataFrame:
    """Per (plant, road group): each setting's standing against the passive family and on the Pareto front.

    Parameters
    ----------
    means : pandas.DataFrame
        Population means (:func:`population_means`).

    Returns
    -------
    pandas.DataFrame
        ``means`` with boolean columns ``beyond_passive_curve`` (comfort vs road holding),
        ``beyond_passive_curve_stroke`` (comfort vs stroke usage, the trade-off a firmer damper
        buys when it costs both comfort and road holding) and ``dominates_every_passive``, all
        three False for passive rows and in a group without passive settings, and ``pareto``
        (comfort vs road holding, over all settings of the group).
    """
    out = []
    for _, g in means.groupby(["plant", "road_group"], sort=False):
        g = g.copy()
        passive = g[g["strategy"] == "constant"].sort_values("current_a")
        active = (g["strategy"] != "constant").to_numpy() & (len(passive) > 0)
        cx = passive[COMFORT].to_numpy()
        for column, y in (("beyond_passive_curve", HOLDING), ("beyond_passive_curve_stroke", STROKE)):
            cy = passive[y].to_numpy()
            g[column] = [bool(a and not weakly_dominated_by_polyline(px, py, cx, cy))
                         for a, px, py in zip(active, g[COMFORT], g[y])]
        hx, hy = cx, passive[HOLDING].to_numpy()
        g["dominates_every_passive"] = [bool(a and np.all((px <= hx) & (py <= hy) & ((px < hx) | (py < hy))))
                                        for a, px, py in zip(active, g[COMFORT], g[HOLDING])]
        g["pareto"] = pareto_mask(g[COMFORT].to_numpy(), g[HOLDING].to_numpy())
        out.append(g)
    return pd.concat(out, ignore_index=True)
