"""Stepped-sine frequency response of the (nonlinear) quarter car per constant current and per controller.

Each point of the map is its own run from equilibrium with ``z_r = Y sin(2 pi f t)``, long
enough for the transient to die out and then a whole number of periods, over which the
first-harmonic gain of every response of :data:`RESPONSES` is fitted
(:mod:`.harmonic`). Constant currents go through the batched plant (all amplitudes and
currents of one frequency in one compiled call); controllers, being Python laws, through
the stepping runner, one run per point.
"""
from __future__ import annotations

import csv
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np
from tqdm import tqdm

from suspension_common.params import (ParameterError, check_int, check_nonnegative, check_positive, config_path,
                                      load_params_file, require)
from ..plant.batch import harmonic_road, simulate_batch
from ..plant.quarter_car import QuarterCarParams
from .harmonic import harmonic_gain, required_duration, steady_window
from .transfer_function import RESPONSES
from suspension_ctrl.registry import make_controller
from ..runner import run_offline
from ..scenario import Scenario

DEFAULT_GRID_FILE = config_path("analysis", "frequency_response.yaml")
_FIELDS = tuple(RESPONSES) + ("z_r_m",)

#: A controller as (strategy, law parameters), see suspension_ctrl.registry.make_controller;
#: plain data, so every run builds a fresh (stateful) controller, in any process.
ControllerSpec = tuple[str, Mapping]


@dataclass(frozen=True)
class FrequencyGrid:
    """Points and timing of a stepped-sine map, validated on construction.

    Parameters
    ----------
    frequencies_hz : tuple of float
        Excitation frequencies [Hz], each > 0.
    amplitudes_m : tuple of float
        Road amplitudes Y [m], each > 0.
    currents_a : tuple of float
        Constant currents of the open-loop map [A], each >= 0 (may be empty for a closed-loop map only).
    settle_periods : float
        Periods allowed for the transient to die out.
    settle_time_s : float
        Least time allowed for the transient [s]; the longer of the two applies.
    fit_periods : int
        Least number of whole periods in the fit window, >= 1.
    min_fit_time_s : float
        Least duration of the fit window [s].

    Raises
    ------
    ParameterError
        If a tuple of frequencies or amplitudes is empty or a value is out of its range.
    """

    frequencies_hz: tuple[float, ...]
    amplitudes_m: tuple[float, ...]
    currents_a: tuple[float, ...]
    settle_periods: float = 1.0
    settle_time_s: float = 3.0
    fit_periods: int = 2
    min_fit_time_s: float = 1.0

    def __post_init__(self):
        for name in ("frequencies_hz", "amplitudes_m"):
            values = getattr(self, name)
            if len(values) == 0:
                raise ParameterError(f"{name} is empty; at least one value is required")
            for i, v in enumerate(values):
                check_positive(f"{name}[{i}]", v)
        for i, v in enumerate(self.currents_a):
            check_nonnegative(f"currents_a[{i}]", v, "A")
        check_nonnegative("settle_periods", self.settle_periods)
        check_nonnegative("settle_time_s", self.settle_time_s, "s")
        check_int("fit_periods", self.fit_periods, 1)
        check_nonnegative("min_fit_time_s", self.min_fit_time_s, "s")

    def duration_s(self, frequency_hz: float) -> float:
        """Shortest run at a frequency: transient and fit window (:func:`.harmonic.required_duration`).

        Parameters
        ----------
        frequency_hz : float
            Excitation frequency [Hz], > 0.

        Returns
        -------
        float
            Duration [s].
        """
        return required_duration(frequency_hz, self.settle_periods, self.settle_time_s, self.fit_periods,
                                 self.min_fit_time_s)

    def window(self, duration_s: float, frequency_hz: float) -> tuple[float, float]:
        """The fit window of a run (:func:`.harmonic.steady_window`).

        Parameters
        ----------
        duration_s : float
            Run duration [s], at least :meth:`duration_s`.
        frequency_hz : float
            Excitation frequency [Hz].

        Returns
        -------
        (float, float)
            ``(start_s, end_s)`` [s].

        Raises
        ------
        ParameterError
            If the run is too short.
        """
        return steady_window(duration_s, frequency_hz, self.settle_periods, self.settle_time_s,
                             self.fit_periods, self.min_fit_time_s)


def load_grid(path: str | Path = DEFAULT_GRID_FILE, **overrides) -> FrequencyGrid:
    """Grid from a params file (config/analysis/frequency_response.yaml by default).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Params file with ``f_min_hz``, ``f_max_hz`` [Hz], ``n_frequencies`` (log-spaced),
        ``amplitudes_m`` [m], ``currents_a`` [A] and optionally the timing entries of
        :class:`FrequencyGrid`.
    **overrides
        Entries that replace the file's (e.g. ``n_frequencies=20``); None leaves the file's value.

    Returns
    -------
    FrequencyGrid
        The validated grid.

    Raises
    ------
    ParameterError
        If an entry is missing or out of range, or ``f_max_hz <= f_min_hz``.
    """
    d = {**load_params_file(path), **{k: v for k, v in overrides.items() if v is not None}}
    where = str(path)
    f_min = check_positive("f_min_hz", require(d, "f_min_hz", where), "Hz")
    f_max = check_positive("f_max_hz", require(d, "f_max_hz", where), "Hz")
    if not f_max > f_min:
        raise ParameterError(f"f_max_hz = {f_max} Hz is not allowed; it must be > f_min_hz = {f_min} Hz")
    n = check_int("n_frequencies", require(d, "n_frequencies", where), 2)
    return FrequencyGrid(tuple(np.geomspace(f_min, f_max, n).tolist()),
                         tuple(float(a) for a in require(d, "amplitudes_m", where)),
                         tuple(float(c) for c in require(d, "currents_a", where)),
                         float(d.get("settle_periods", 1.0)), float(d.get("settle_time_s", 3.0)),
                         int(d.get("fit_periods", 2)), float(d.get("min_fit_time_s", 1.0)))


@dataclass
class GainMap:
    """Complex gains over z_r: ``gains[response][label, amplitude, frequency]``.

    Parameters
    ----------
    kind : str
        ``"current"`` (open loop, one curve per constant current) or ``"controller"`` (closed loop).
    labels : list of str
        Curve labels, e.g. ``"0.5 A"`` or a controller preset name.
    amplitudes_m : numpy.ndarray
        Road amplitudes Y [m].
    frequencies_hz : numpy.ndarray
        Excitation frequencies [Hz].
    gains : dict of str to numpy.ndarray
        Complex gain by response field of :data:`.transfer_function.RESPONSES`, shaped
        ``(labels, amplitudes, frequencies)``; ``a_s_mps2`` in 1/s^2, the others in m/m.
    """

    kind: str                       # "current" or "controller"
    labels: list[str]
    amplitudes_m: np.ndarray
    frequencies_hz: np.ndarray
    gains: dict[str, np.ndarray]

    def magnitude(self, label: str, amplitude_m: float) -> dict[str, np.ndarray]:
        """|gain| per frequency for every response, for one curve.

        Parameters
        ----------
        label : str
            One of :attr:`labels`.
        amplitude_m : float
            One of :attr:`amplitudes_m` [m] (matched within a relative 1e-9).

        Returns
        -------
        dict of str to numpy.ndarray
            |gain| per frequency by response field.

        Raises
        ------
        ParameterError
            If the label or the amplitude is not in the map.
        """
        li = self._index(self.labels, label, "label")
        ai = self._index(list(self.amplitudes_m), amplitude_m, "amplitude_m")
        return {r: np.abs(g[li, ai]) for r, g in self.gains.items()}

    @staticmethod
    def _index(values: list, value, name: str) -> int:
        for i, v in enumerate(values):
            if v == value or (isinstance(v, float) and math.isclose(v, float(value), rel_tol=1e-9)):
                return i
        raise ParameterError(f"{name} = {value!r} is not in the map; available: {', '.join(map(str, values))}")

    def write_csv(self, path: str | Path) -> Path:
        """One row per (label, amplitude, frequency): gain and phase of every response.

        Parameters
        ----------
        path : str or pathlib.Path
            CSV file to write (its folder is created).

        Returns
        -------
        pathlib.Path
            The file written; columns ``<response>_gain`` and ``<response>_phase_deg`` [deg].
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([self.kind, "amplitude_m", "frequency_hz"]
                       + [f"{r}_{part}" for r in RESPONSES for part in ("gain", "phase_deg")])
            for li, label in enumerate(self.labels):
                for ai, amp in enumerate(self.amplitudes_m):
                    for fi, f in enumerate(self.frequencies_hz):
                        g = [self.gains[r][li, ai, fi] for r in RESPONSES]
                        w.writerow([label, f"{amp:.6g}", f"{f:.6g}"]
                                   + [f"{x:.6g}" for c in g for x in (abs(c), math.degrees(np.angle(c)))])
        return path


def current_label(current_a: float) -> str:
    """Label of a constant-current curve.

    Parameters
    ----------
    current_a : float
        The current [A].

    Returns
    -------
    str
        E.g. ``"0.5 A"``.
    """
    return f"{current_a:g} A"


def _empty_gains(n_labels: int, grid: FrequencyGrid) -> dict[str, np.ndarray]:
    shape = (n_labels, len(grid.amplitudes_m), len(grid.frequencies_hz))
    return {r: np.full(shape, np.nan, dtype=complex) for r in RESPONSES}


def _fit(t_s: np.ndarray, record: Mapping[str, np.ndarray], f: float, window) -> dict[str, np.ndarray]:
    """Gains of every response over z_r; record arrays (runs x samples) or (samples,)."""
    return {r: harmonic_gain(t_s, record[r], record["z_r_m"], f, window) for r in RESPONSES}


def _steps(grid: FrequencyGrid, f: float, control_period_s: float) -> tuple[int, float]:
    n = math.ceil(grid.duration_s(f) / control_period_s - 1e-9)
    return n, n * control_period_s


def current_map(params: QuarterCarParams, grid: FrequencyGrid, *, control_period_s: float = 0.001,
                substeps: int = 10, batched: bool = True, workers: int | None = None,
                progress: bool = False) -> GainMap:
    """Open-loop map: one curve per constant current of ``grid.currents_a``.

    Parameters
    ----------
    params : QuarterCarParams
        Plant (quarter car with MR damper).
    grid : FrequencyGrid
        Frequencies, amplitudes, currents and timing; ``currents_a`` must not be empty.
    control_period_s : float, optional
        Sample and control period [s], > 0.
    substeps : int, optional
        RK4 substeps per control period.
    batched : bool, optional
        True runs all amplitudes and currents of a frequency in one compiled call; False runs
        every point through the stepping runner instead (same numbers, for comparison and
        benchmarking).
    workers : int, optional
        Threads of the batched call (None: one per CPU), or processes of the stepped runs (None: 1).
    progress : bool, optional
        Show a progress bar.

    Returns
    -------
    GainMap
        Kind ``"current"``, one curve per current of ``grid.currents_a``.

    Raises
    ------
    ParameterError
        If ``grid.currents_a`` is empty or ``control_period_s`` is not positive.
    """
    if not grid.currents_a:
        raise ParameterError("currents_a is empty; at least one current is required")
    dt = check_positive("control_period_s", control_period_s, "s")
    gains = _empty_gains(len(grid.currents_a), grid)
    if not batched:
        controllers = {current_label(c): ("passive", {"passive.current_a": c}) for c in grid.currents_a}
        stepped = controller_map(params, controllers, grid, control_period_s=dt, substeps=substeps,
                                 workers=workers or 1, progress=progress)
        stepped.kind = "current"
        return stepped
    n_a, n_c = len(grid.amplitudes_m), len(grid.currents_a)
    amps = np.repeat(grid.amplitudes_m, n_c)           # run index = amplitude * n_c + current
    currents = np.tile(grid.currents_a, n_a)
    for fi, f in enumerate(tqdm(grid.frequencies_hz, desc="frequency response (currents)", disable=not progress)):
        n_steps, duration = _steps(grid, f, dt)
        out = simulate_batch(params, harmonic_road(amps, np.full(amps.size, f)), currents, dt, substeps, n_steps,
                             fields=_FIELDS, workers=workers)
        for r, g in _fit(out["t_s"], out, f, grid.window(duration, f)).items():
            gains[r][:, :, fi] = g.reshape(n_a, n_c).T
    return GainMap("current", [current_label(c) for c in grid.currents_a], np.array(grid.amplitudes_m),
                   np.array(grid.frequencies_hz), gains)


def _controller_point(params: QuarterCarParams, spec: ControllerSpec, amplitude_m: float, frequency_hz: float,
                      grid: FrequencyGrid, control_period_s: float, substeps: int) -> dict[str, complex]:
    """Gains of one closed-loop run (module level so worker processes can run it)."""
    _, duration = _steps(grid, frequency_hz, control_period_s)
    # The harmonic road is defined by distance, z_r = Y sin(2 pi f x / v); any speed v gives the same input.
    scenario = Scenario("frequency_response", params.name,
                        {"type": "harmonic", "amplitude_m": amplitude_m, "frequency_hz": frequency_hz},
                        10.0, duration, control_period_s, substeps)
    traj = run_offline(scenario, make_controller(spec[0], spec[1], control_period_s), params=params)
    # Drop sample 0 (t = 0) so the samples are those of the batched mode.
    record = {name: traj[name][1:] for name in _FIELDS}
    return _fit(traj["t_s"][1:], record, frequency_hz, grid.window(duration, frequency_hz))


def _run_points(args: list[tuple], workers: int):
    """Results of :func:`_controller_point` for every argument tuple, in order."""
    if workers == 1:
        yield from (_controller_point(*a) for a in args)
    else:
        with ProcessPoolExecutor(workers) as pool:
            yield from pool.map(_controller_point, *zip(*args))


def controller_map(params: QuarterCarParams, controllers: Mapping[str, ControllerSpec], grid: FrequencyGrid, *,
                   control_period_s: float = 0.001, substeps: int = 10, workers: int = 1,
                   progress: bool = False) -> GainMap:
    """Closed-loop map: one curve per controller.

    Parameters
    ----------
    params : QuarterCarParams
        Plant (quarter car with MR damper).
    controllers : mapping of str to (str, mapping)
        ``label -> (strategy, law params)`` (:data:`ControllerSpec`), e.g. from
        :func:`suspension_ctrl.registry.load_controller_preset`; every run builds a fresh controller.
    grid : FrequencyGrid
        Frequencies, amplitudes and timing (its currents are not used).
    control_period_s : float, optional
        Control period [s], > 0.
    substeps : int, optional
        RK4 substeps per control period.
    workers : int, optional
        Processes for the runs, >= 1 (1 runs them in this process).
    progress : bool, optional
        Show a progress bar.

    Returns
    -------
    GainMap
        Kind ``"controller"``, one curve per label of ``controllers``.

    Raises
    ------
    ParameterError
        If ``control_period_s`` is not positive or ``workers`` < 1.
    """
    dt = check_positive("control_period_s", control_period_s, "s")
    workers = check_int("workers", workers, 1)
    labels = list(controllers)
    gains = _empty_gains(len(labels), grid)
    points = [(li, ai, fi) for li in range(len(labels)) for ai in range(len(grid.amplitudes_m))
              for fi in range(len(grid.frequencies_hz))]
    args = [(params, controllers[labels[li]], grid.amplitudes_m[ai], grid.frequencies_hz[fi], grid, dt, substeps)
            for li, ai, fi in points]
    results = _run_points(args, workers)
    for (li, ai, fi), point in zip(points, tqdm(results, total=len(points), desc="frequency response (controllers)",
                                                disable=not progress)):
        for r, g in point.items():
            gains[r][li, ai, fi] = g
    return GainMap("controller", labels, np.array(grid.amplitudes_m), np.array(grid.frequencies_hz), gains)
