"""Stress history of a component under a recorded run, with safety, DLF and fatigue summary.

Quasi-static: one unit-load solution per load channel (influence coefficients), so the
stress history is the channel forces times a small matrix. Transient: the channel
forces drive the component's Newmark model from its static equilibrium. Both add the
static preload, so totals are what the part really carries.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..fe.newmark import NewmarkState, NewmarkStepper
from suspension_common.params import ParameterError, check_choice, require
from .component import ComponentModel
from .fatigue import miner_damage, rainflow_cycles
from .recovery import STRESS_KINDS, complete_stresses

MODES = ("quasi_static", "transient")
# Damage per km (and life in km or hours) extrapolates a run linearly. That means something where
# the run samples a stationary road, and nothing where a few events (a bump, a kerb) carry the damage:
# two bumps over 28 m scaled to a kilometre is a road of 70 bumps per km that nobody drove. The rule:
# per km only where the run covers PER_KM_MIN_DISTANCE_KM and the point sees PER_KM_MIN_CYCLES load
# cycles of at least PER_KM_CYCLE_FRACTION of its largest range; else the damage is per event.
#: 100 m: 9 s at 40 km/h, over ten cycles of the 1-1.5 Hz body mode; the shortest road sample worth a km.
PER_KM_MIN_DISTANCE_KM = 0.1
#: A random road gives ~75 such cycles per 100-200 m at the arm (ISO C/D, 40-80 km/h), a bump 2-5 per event.
PER_KM_MIN_CYCLES = 20.0
#: With the S-N slope 1/|b| ~ 6, a cycle of a tenth of the largest range does ~1e-6 of its damage: not a load cycle.
PER_KM_CYCLE_FRACTION = 0.1


@dataclass
class PointSummary:
    """Static and peak stress, safety factors, damage and life of one recovery point over a run."""

    name: str
    static_von_mises_pa: float
    peak_von_mises_pa: float
    dynamic_load_factor: float       # peak / static von Mises (nan without preload)
    safety_factor_yield: float
    safety_factor_ultimate: float
    damage: float                    # Miner damage of the run (the event)
    damage_per_km: float             # nan unless the run is long enough (damage_basis "per km")
    life_km: float                   # nan unless damage_basis is "per km", as life_h
    life_h: float
    load_cycles: float = 0.0         # rainflow cycles of >= PER_KM_CYCLE_FRACTION of the largest range
    damage_basis: str = "per event"  # "per km" where the run stands for a road (damage_basis_of)


@dataclass
class StressResult:
    """Stress histories at the recovery points of one run, with their :class:`PointSummary`."""

    component: str
    mode: str
    material: str
    t_s: np.ndarray
    stresses: dict[str, np.ndarray]  # kind -> (n_t x n_points) [Pa]
    static: dict[str, np.ndarray]    # kind -> (n_points,) under the static preload
    point_names: list[str]           # recovery points, the columns of ``stresses``
    points: list[PointSummary] = field(default_factory=list)   # filled by :func:`analyse`
    distance_km: float = float("nan")

    @property
    def critical(self) -> PointSummary:
        """The point with the highest peak von Mises stress."""
        return max(self.points, key=lambda p: p.peak_von_mises_pa)


def _time(history: Mapping[str, np.ndarray]) -> np.ndarray:
    t = np.asarray(require(history, "t_s", "history"), dtype=float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise ParameterError("t_s must be a strictly increasing 1-D series with at least 2 samples")
    return t


def _distance_km(history: Mapping[str, np.ndarray], t: np.ndarray) -> float:
    if "x_m" in history:
        x = np.asarray(history["x_m"], dtype=float)
        return float(x[-1] - x[0]) / 1e3
    if "speed_mps" in history:
        return float(np.trapezoid(np.asarray(history["speed_mps"], dtype=float), t)) / 1e3
    return float("nan")


def stress_history(component: ComponentModel, history: Mapping[str, np.ndarray],
                   mode: str = "quasi_static") -> StressResult:
    """Stress histories at the recovery points (``points`` left empty: see :func:`analyse`).

    ``history`` maps SuspensionState field names to arrays (a loaded .npz/.csv/bag);
    an offline-runner Trajectory is accepted as is.
    """
    check_choice("mode", mode, MODES)
    history = getattr(history, "columns", history)
    t = _time(history)
    forces = component.force_history(history)            # (n_t, n_loads)
    model, maps = component.model, component.maps
    kinds = {k: getattr(maps, k) for k in STRESS_KINDS}
    u_static, influence = component.unit_solutions        # influence: (n_dof, n_loads) unit-load solutions
    static = complete_stresses({k: A @ u_static for k, A in kinds.items()})
    if mode == "quasi_static":
        dynamic = {k: forces @ (A @ influence).T for k, A in kinds.items()}
    else:
        dt = np.diff(t)
        if np.ptp(dt) > 1e-6 * dt.mean():
            raise ParameterError(f"t_s is not uniformly sampled (steps {dt.min():.6g}..{dt.max():.6g} s); "
                                 "transient mode needs a constant step")
        stepper = NewmarkStepper.from_model(model, float(dt.mean()))
        P = component.load_matrix()
        free = model.free_dofs
        # Start in equilibrium with the first sample, held long enough for any
        # viscoelastic branch to have relaxed (branch forces zero).
        u0 = model.static(P @ forces[0], modulus="relaxed")[free]
        rest = stepper.rest_state()
        stepper.reset(NewmarkState(t[0], u0, rest.v, rest.a, rest.q))
        u = np.vstack([u0, stepper.run(forces[1:] @ P[free].T)])
        on_free = maps.restricted(free)
        dynamic = {k: u @ getattr(on_free, k).T for k in STRESS_KINDS}
    total = complete_stresses({k: dynamic[k] + static[k] for k in STRESS_KINDS})
    return StressResult(component.name, mode, component.material.name, t, total, static, maps.names,
                        distance_km=_distance_km(history, t))


def load_cycles(cycles: np.ndarray) -> float:
    """Rainflow cycles (rows range, mean, count) of at least :data:`PER_KM_CYCLE_FRACTION` of the largest range.

    Parameters
    ----------
    cycles : numpy.ndarray
        ``(n, 3)`` rows of :func:`.fatigue.rainflow_cycles`.

    Returns
    -------
    float
        Their count (half cycles count 0.5); 0 without cycles or without a range.
    """
    cycles = np.asarray(cycles, dtype=float).reshape(-1, 3)
    if not len(cycles) or cycles[:, 0].max() <= 0.0:       # a constant stress has no load cycle
        return 0.0
    return float(np.sum(cycles[cycles[:, 0] >= PER_KM_CYCLE_FRACTION * cycles[:, 0].max(), 2]))


def damage_basis_of(distance_km: float, n_load_cycles: float) -> str:
    """``"per km"`` where a run is long enough for damage per km to mean something, else ``"per event"``.

    Parameters
    ----------
    distance_km : float
        Distance the run covers [km] (NaN if unknown).
    n_load_cycles : float
        :func:`load_cycles` of the point.

    Returns
    -------
    str
        ``"per km"`` if ``distance_km >= PER_KM_MIN_DISTANCE_KM`` and ``n_load_cycles >= PER_KM_MIN_CYCLES``.

    Examples
    --------
    MR Test 1 (two bumps over 28 m) is an event; 167 m of ISO D with 78 load cycles is a road:

    >>> damage_basis_of(0.028, 4.5), damage_basis_of(0.167, 78.0)
    ('per event', 'per km')
    """
    long_enough = distance_km >= PER_KM_MIN_DISTANCE_KM and n_load_cycles >= PER_KM_MIN_CYCLES
    return "per km" if long_enough else "per event"


def analyse(component: ComponentModel, history: Mapping[str, np.ndarray], mode: str = "quasi_static") -> StressResult:
    """:func:`stress_history` plus, per point, peak, DLF, safety factors and fatigue damage/life.

    Damage is per run (the event) always; per km, life in km and in hours only where
    :func:`damage_basis_of` says the run stands for a road (NaN otherwise).
    """
    result = stress_history(component, history, mode)
    t, total, static = result.t_s, result.stresses, result.static
    duration_h = (t[-1] - t[0]) / 3600.0
    for j, name in enumerate(result.point_names):
        peak = float(np.max(total["von_mises"][:, j]))
        st = float(static["von_mises"][j])
        sf_y, sf_u = component.material.safety_factors(peak)
        cycles = rainflow_cycles(total["signed_von_mises"][:, j])
        damage = miner_damage(cycles, component.sn_curve)
        n_load = load_cycles(cycles)
        basis = damage_basis_of(result.distance_km, n_load)
        d_km = damage / result.distance_km if basis == "per km" else float("nan")
        life_km = _reciprocal(d_km)
        life_h = float(duration_h) * _reciprocal(damage) if basis == "per km" else float("nan")
        result.points.append(PointSummary(name, st, peak, peak / st if st > 0 else float("nan"), sf_y, sf_u,
                                          damage, d_km, life_km, life_h, n_load, basis))
    return result


def _reciprocal(x: float) -> float:
    """1/x with 1/0 = inf and nan kept (no distance travelled)."""
    if x != x:
        return float("nan")
    return float("inf") if x == 0.0 else 1.0 / x
