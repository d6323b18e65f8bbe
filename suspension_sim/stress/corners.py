"""FE stress of a vehicle run per corner: each corner's strut forces through the quarter car's post-processor.

A vehicle history (VEHICLE_FIELDS columns: a :class:`~suspension_sim.vehicle.VehicleTrajectory`,
or a vehicle bag as :func:`.history.load_history` reads it) holds one quarter-car sample per
corner under ``fl_``, ``fr_``, ``rl_``, ``rr_``. Each corner's columns, under their quarter-car
names, go through :func:`.postprocess.analyse` unchanged: one call per corner, the same load
channels (``spring_force_n + damper_force_n`` of that corner for a strut-loaded part).

The static preload follows the corner. A channel's ``static_n`` in a component file is its
``scale`` times the static body load of the file's own corner (lower_a_arm: -2 x 3924 N); at
a vehicle corner it becomes ``scale`` times that corner's static body load m_s,c g, which the
CG position makes differ front to rear (:meth:`~suspension_sim.vehicle.params.VehicleParams.corner_sprung_masses_kg`).

:func:`stress_summary` turns the four results into a study row's columns: each summary value
of every corner's critical point, and the worst corner's (lowest safety factor, highest
stress, load factor and damage), so a durability verdict reads a vehicle row as a quarter car's.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..vehicle.params import CORNERS, VehicleParams
from .component import ComponentModel
from .postprocess import MODES, StressResult, analyse

#: A study row's stress columns (quarter car and vehicle): column -> attribute of the critical
#: :class:`.postprocess.PointSummary` (damage per km NaN where the run is an event).
SUMMARY_COLUMNS = {"peak_von_mises_pa": "peak_von_mises_pa", "safety_factor_yield": "safety_factor_yield",
                   "dynamic_load_factor": "dynamic_load_factor", "fatigue_damage_per_event": "damage",
                   "fatigue_damage_per_km": "damage_per_km"}
#: The worst of several corners in each column: the lowest safety factor, the highest of the others.
WORST = {name: min if name == "safety_factor_yield" else max for name in SUMMARY_COLUMNS}
#: Per-corner stress columns of a vehicle row: ``<corner>_<summary column>``, FL FR RL RR.
CORNER_SUMMARY_COLUMNS = tuple(f"{c}_{name}" for c in CORNERS for name in SUMMARY_COLUMNS)


def is_vehicle_history(history: Mapping[str, np.ndarray]) -> bool:
    """Whether ``history`` holds the four corners of a vehicle run (``fl_t_s`` ... ``rr_t_s``).

    Examples
    --------
    >>> is_vehicle_history({"t_s": [0.0]}), is_vehicle_history({f"{c}_t_s": [0.0] for c in CORNERS})
    (False, True)
    """
    return all(f"{c}_t_s" in history for c in CORNERS)


def corner_history(history: Mapping[str, np.ndarray], corner: str) -> dict[str, np.ndarray]:
    """One corner's columns of a vehicle history under their quarter-car names (``fl_t_s`` -> ``t_s``).

    Examples
    --------
    >>> corner_history({"fl_t_s": 1, "rr_t_s": 2, "heave_m": 3}, "rr")
    {'t_s': 2}
    """
    prefix = f"{corner}_"
    return {name[len(prefix):]: values for name, values in history.items() if name.startswith(prefix)}


def analyse_corners(component: ComponentModel, history: Mapping[str, np.ndarray], car: VehicleParams | None = None,
                    mode: str = MODES[0]) -> dict[str, StressResult]:
    """:func:`.postprocess.analyse` of every corner of a vehicle history, FL FR RL RR.

    Parameters
    ----------
    component : ComponentModel
        The part at each corner (:func:`.component.load_component`).
    history : mapping of str to numpy.ndarray
        VEHICLE_FIELDS columns of a vehicle run or bag.
    car : VehicleParams, optional
        The vehicle: each corner's static preload from its static body load (see the module);
        None keeps the component file's preload at every corner.
    mode : str, optional
        ``quasi_static`` or ``transient``, as :func:`.postprocess.analyse`.

    Returns
    -------
    dict of str to StressResult
        Corner name (``fl`` ...) -> its stresses, with the summary per recovery point.
    """
    loads_n = [None] * len(CORNERS) if car is None else car.corner_sprung_masses_kg() * car.gravity_mps2
    return {c: analyse(component if load is None else component.preloaded(float(load)),
                       corner_history(history, c), mode)
            for c, load in zip(CORNERS, loads_n)}


def point_summary(result: StressResult) -> dict[str, float]:
    """:data:`SUMMARY_COLUMNS` of a result's critical point: a quarter-car row's stress columns, a corner's."""
    return {name: float(getattr(result.critical, attribute)) for name, attribute in SUMMARY_COLUMNS.items()}


def stress_summary(results: Mapping[str, StressResult]) -> dict[str, Any]:
    """A vehicle row's stress columns from :func:`analyse_corners`: per corner and the worst corner's.

    Parameters
    ----------
    results : mapping of str to StressResult
        Corner name -> its stresses (:func:`analyse_corners`).

    Returns
    -------
    dict of str to object
        :data:`SUMMARY_COLUMNS` of the worst corner of each (the lowest safety factor, the highest
        of the others; a NaN corner, e.g. damage per km of a corner whose run is an event, is left
        out, NaN where every corner is), ``stress_worst_corner`` (the corner of the lowest safety
        factor) and :data:`CORNER_SUMMARY_COLUMNS` (each corner's critical point).

    Examples
    --------
    >>> from types import SimpleNamespace as S
    >>> point = lambda sf: S(critical=S(peak_von_mises_pa=1e8 / sf, safety_factor_yield=sf, dynamic_load_factor=1.2,
    ...                                 damage=1e-9 / sf, damage_per_km=math.nan))
    >>> row = stress_summary({"fl": point(4.0), "fr": point(3.0), "rl": point(5.0), "rr": point(6.0)})
    >>> row["safety_factor_yield"], row["stress_worst_corner"], row["rl_safety_factor_yield"]
    (3.0, 'fr', 5.0)
    >>> math.isnan(row["fatigue_damage_per_km"])
    True
    """
    per_corner = {c: point_summary(results[c]) for c in CORNERS}
    row: dict[str, Any] = {}
    for name, worst in WORST.items():
        finite = [v[name] for v in per_corner.values() if not math.isnan(v[name])]
        row[name] = worst(finite) if finite else math.nan
    row["stress_worst_corner"] = min(CORNERS, key=lambda c: per_corner[c]["safety_factor_yield"])
    row.update({f"{c}_{name}": value for c, values in per_corner.items() for name, value in values.items()})
    return row
