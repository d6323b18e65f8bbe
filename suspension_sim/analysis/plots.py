"""PNG figures for the analysis reports (matplotlib, Agg backend: no display needed)."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend must be chosen first)
import numpy as np  # noqa: E402

from .metrics import METRIC_INFO  # noqa: E402
from .transfer_function import RESPONSES  # noqa: E402

#: Time-history panels: SuspensionState field -> axis label.
TIME_FIELDS = {"a_s_mps2": "zs'' [m/s^2]", "z_def_m": "z_def [m]", "z_t_m": "z_t [m]", "current_a": "current [A]"}


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def log_axis_values(values) -> np.ndarray:
    """``values`` as floats with every value a log axis cannot show (<= 0, NaN, inf) as NaN, which is not drawn.

    Parameters
    ----------
    values : array_like
        Values for a log axis.

    Returns
    -------
    numpy.ndarray
        The finite positive values, NaN elsewhere.

    Examples
    --------
    >>> log_axis_values([1e-3, 0.0, -2.0, float("inf"), float("nan"), 5.0]).tolist()
    [0.001, nan, nan, nan, nan, 5.0]
    """
    v = np.asarray(values, dtype=float)
    return np.where(np.isfinite(v) & (v > 0), v, np.nan)


def set_log_scale(ax, axis: str, values) -> bool:
    """Put ``axis`` ("x" or "y") of ``ax`` on a log scale where ``values`` hold a finite positive value.

    Matplotlib refuses a log axis with nothing to show ("Data cannot be log-scaled"); then the axis
    stays linear and False says so.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    axis : str
        ``"x"`` or ``"y"``.
    values : array_like
        Every value drawn on that axis.

    Returns
    -------
    bool
        Whether the axis is logarithmic.
    """
    positive = bool(np.any(np.isfinite(log_axis_values(np.ravel(values)))))
    if positive:
        getattr(ax, f"set_{axis}scale")("log")
    return positive


def plot_gain_map(frequency_hz: np.ndarray, curves: Mapping[str, Mapping[str, np.ndarray]], title: str,
                  path: str | Path, reference: Mapping[str, np.ndarray] | None = None,
                  reference_label: str = "analytic") -> Path:
    """Gain vs frequency (log gain), one panel per response of RESPONSES, one curve per label.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies [Hz] of every curve.
    curves : mapping of str to mapping of str to numpy.ndarray
        Label (e.g. ``"0.5 A"``, ``"feb"``) -> response field -> |gain| per frequency.
    title : str
        Figure title.
    path : str or pathlib.Path
        PNG file to write (its folder is created).
    reference : mapping of str to numpy.ndarray, optional
        Response field -> |gain| drawn dashed (e.g. the linear model).
    reference_label : str, optional
        Legend label of ``reference``.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    for ax, (field, label) in zip(axes.flat, RESPONSES.items()):
        drawn = []
        for curve, gains in curves.items():
            drawn.append(log_axis_values(gains[field]))
            ax.plot(frequency_hz, drawn[-1], marker=".", ms=3, lw=1.2, label=curve)
        if reference is not None:
            drawn.append(log_axis_values(reference[field]))
            ax.plot(frequency_hz, drawn[-1], "k--", lw=1, label=reference_label)
        set_log_scale(ax, "y", drawn)
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("frequency [Hz]")
    axes[0, 0].legend(fontsize=8, ncol=2)
    fig.suptitle(title)
    return _save(fig, path)


def plot_metric_bars(rows: Sequence[Mapping[str, object]], metrics: Sequence[str], path: str | Path,
                     title: str) -> Path:
    """Grouped bars: one group per scenario, one bar per controller, one panel per metric.

    Parameters
    ----------
    rows : sequence of mapping
        One row per run with ``"scenario"``, ``"controller"`` and the metric values (as
        :meth:`.scenario_matrix.RunResult.row`); a missing pair leaves a gap.
    metrics : sequence of str
        Keys of :data:`.metrics.METRIC_INFO`, one panel each.
    path : str or pathlib.Path
        PNG file to write (its folder is created).
    title : str
        Figure title.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    scenarios = list(dict.fromkeys(str(r["scenario"]) for r in rows))
    controllers = list(dict.fromkeys(str(r["controller"]) for r in rows))
    value = {(str(r["scenario"]), str(r["controller"])): r for r in rows}
    width_in = max(8.0, 0.6 * len(scenarios) * len(controllers))
    fig, axes = plt.subplots(len(metrics), 1, figsize=(width_in, 2.6 * len(metrics)), squeeze=False)
    width = 0.8 / len(controllers)
    x = np.arange(len(scenarios))
    for ax, metric in zip(axes[:, 0], metrics):
        for i, ctrl in enumerate(controllers):
            heights = [float(value[(s, ctrl)][metric]) if (s, ctrl) in value else np.nan for s in scenarios]
            ax.bar(x + (i - (len(controllers) - 1) / 2) * width, heights, width, label=ctrl)
        unit, meaning = METRIC_INFO[metric]
        ax.set_ylabel(f"{metric}\n[{unit}]", fontsize=8)
        ax.set_title(meaning, fontsize=9)
        ax.set_xticks(x, scenarios, fontsize=8, rotation=15)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=min(len(controllers), 6))
    fig.suptitle(title)
    return _save(fig, path)


def plot_time_histories(runs: Mapping[str, Mapping[str, np.ndarray]], title: str, path: str | Path) -> Path:
    """Body acceleration, deflections and current vs time, one curve per run label.

    Parameters
    ----------
    runs : mapping of str to mapping of str to numpy.ndarray
        Run label -> SuspensionState columns, at least ``t_s`` and the fields of :data:`TIME_FIELDS`.
    title : str
        Figure title.
    path : str or pathlib.Path
        PNG file to write (its folder is created).

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    fig, axes = plt.subplots(len(TIME_FIELDS), 1, figsize=(10, 8), sharex=True)
    for ax, (field, label) in zip(axes, TIME_FIELDS.items()):
        for run, state in runs.items():
            ax.plot(state["t_s"], state[field], lw=0.9, label=run)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(fontsize=8, ncol=min(len(runs), 6))
    fig.suptitle(title)
    return _save(fig, path)
