"""The stepping plant a scenario's preset describes: the one factory above both simulations.

:class:`~suspension_sim.simulation.Simulation` (quarter car) and
:class:`~suspension_sim.fe_simulation.FESimulation` (FE corner, built on it) sit below this
module; presets are read by :func:`suspension_sim.plant.presets.load_plant_preset`.
"""
from __future__ import annotations

from typing import Any

from suspension_common.params import ParameterError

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


def build_simulation(scenario_values: dict[str, Any]) -> Simulation:
    """Build the simulation that scenario parameters describe (plant preset, road, the files they name).

    Parameters
    ----------
    scenario_values : dict
        Flat scenario parameters, as :data:`~suspension_sim.scenario.SCENARIO_PARAMETERS` names them.

    Returns
    -------
    Simulation
        The quarter car or FE corner, its kernels compiled.

    Raises
    ------
    ParameterError
        Whatever fails (a preset file that does not parse, a missing road file, ...), with
        the one-line reason: nothing a parameter names may crash a node that builds it.
    """
    try:
        return make_simulation(Scenario.from_params(scenario_values))
    except ParameterError:
        raise
    except Exception as exc:   # noqa: BLE001 (the reason goes back to the caller)
        raise ParameterError(f"scenario (plant '{scenario_values.get('plant')}', road "
                             f"'{scenario_values.get('road.type')}') cannot be built: "
                             f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None
