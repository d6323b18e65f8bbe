"""The stepping plant a scenario's preset describes: the one factory above both simulations.

:class:`~suspension_sim.simulation.Simulation` (quarter car) and
:class:`~suspension_sim.fe_simulation.FESimulation` (FE corner, built on it) sit below this
module; presets are read by :func:`suspension_sim.plant.presets.load_plant_preset`.
"""
from __future__ import annotations

from .fe_simulation import FESimulation
from .plant.fe_corner import FECornerParams
from .plant.presets import load_plant_preset
from .plant.quarter_car import QuarterCarParams
from .scenario import Scenario
from .simulation import Simulation


def make_simulation(scenario: Scenario, params: QuarterCarParams | FECornerParams | None = None) -> Simulation:
    """The plant of ``scenario``'s preset (or ``params``, already built).

    The FE corner (:class:`FESimulation`) for a preset with an FE ``model``, else the
    quarter car (:class:`Simulation`).
    """
    if params is None:
        params = load_plant_preset(scenario.plant)
    return Simulation(scenario, params) if isinstance(params, QuarterCarParams) else FESimulation(scenario, params)
