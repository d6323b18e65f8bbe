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
"""
from __future__ import annotations

from dataclasses import replace
from typing import Mapping

import numpy as np

from ..vehicle.params import CORNERS, VehicleParams
from .component import ComponentModel
from .postprocess import MODES, StressResult, analyse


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


def corner_component(component: ComponentModel, static_body_load_n: float) -> ComponentModel:
    """``component`` with each channel's static preload at a corner carrying ``static_body_load_n`` [N] at rest."""
    return replace(component, loads=[replace(ch, static_n=ch.scale * static_body_load_n) for ch in component.loads])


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
    return {c: analyse(component if load is None else corner_component(component, float(load)),
                       corner_history(history, c), mode)
            for c, load in zip(CORNERS, loads_n)}
