"""Executing study runs: a chunk of :class:`RunSpec` -> one result row per run.

This is what a Dask task (or the in-process executor) calls; it needs nothing but the
runs themselves. Every run of a quarter-car plant goes through the batched SIMD plant
(:func:`simulate_batch`): the passive members (constant currents, linear and valved
dampers) as open-loop lanes, the control laws as closed-loop lanes, each lane's compiled
law evaluated in the loop; the runs of an FE corner go through the stepped loop of
:func:`run_offline`. Batched and stepped give the same numbers for the same run, bit for
bit, so a row never depends on how the runs were chunked or grouped.
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

import numpy as np

from suspension_ctrl.failsafe import Controller
from suspension_ctrl.registry import make_controller
from ..analysis.equivalent_damping import equivalent_damping_ratio
from ..analysis.metrics import compute_metrics
from ..analysis.scenario_matrix import metric_references
from ..plant import kernel
from ..plant.batch import MAX_GROUP_RUNS, simulate_batch
from ..nonfinite import check_finite_record
from ..plant.quarter_car import QuarterCarParams, road_time_grid
from ..runner import Trajectory, run_offline
from ..simulation import Simulation, sample_stamps
from ..stress.corners import point_summary
from ..stress.postprocess import analyse
from .design import ControllerSetting, RunSpec, StressSpec, definition_digest, stress_component
from .vehicle import VehicleRunSpec, vehicle_factor_row, vehicle_result_row

_STAMP_COLUMNS = [kernel.OUT[f] for f in kernel.STAMP_FIELDS]
#: ``status`` of a row: the run gave its numbers, or it stopped with a ParameterError (its ``error`` says why).
STATUS_OK, STATUS_FAILED = "ok", "failed"


def plant_of(run: RunSpec):
    """The run's plant as it runs (:attr:`.design.RunSpec.effective_plant`), built once per process.

    Parameters
    ----------
    run : RunSpec
        Any run; its effective plant's definition is the cache key.

    Returns
    -------
    QuarterCarParams or FE corner parameters
        The built plant, shared by every run of the same plant definition in this process.
    """
    return run.effective_plant.build()


def batchable(run: RunSpec) -> bool:
    """A run on a quarter car (a passive member or a control law): the batched plant can run it.

    Parameters
    ----------
    run : RunSpec
        The run to route.

    Returns
    -------
    bool
        Whether :func:`run_group` can run it (never a vehicle run: those are stepped).
    """
    return isinstance(run, RunSpec) and isinstance(plant_of(run), QuarterCarParams)


def controller_of(setting: ControllerSetting) -> Controller:
    """A fresh controller of a law's setting (not a constant one), as both the batch and the stepped loop build it."""
    return make_controller(setting.strategy, dict(setting.params), setting.control_period_s)


def run_group(runs: Sequence[RunSpec]) -> list[Trajectory]:
    """Trajectories of runs of one quarter-car plant and one timing, as lanes of the batched plant.

    Passive members run as open-loop lanes, control laws as closed-loop lanes (their compiled law in
    the loop); lanes on the same road share its heights. The numbers equal those of
    :func:`run_stepped`, bit for bit.

    Parameters
    ----------
    runs : sequence of RunSpec
        Batchable runs (:func:`batchable`) of one effective plant (damper included), control period,
        substep count and duration, all passive or all laws, as :func:`batch_groups` forms them.

    Returns
    -------
    list of Trajectory
        One per run, in order, from the sample at rest to the last period.
    """
    params = plant_of(runs[0])
    sc = runs[0].scenario
    n, dt, substeps = sc.n_steps, sc.control_period_s, sc.substeps
    sims: dict[str, Simulation] = {}      # road definition -> a simulation at rest on it (one per road)
    lane_sims = []
    for run in runs:
        key = definition_digest(run.road.definition())
        if key not in sims:
            sims[key] = Simulation(run.scenario, params)
        lane_sims.append(sims[key])
    cache: dict[str, Any] = {}

    def heights(i: int, t: np.ndarray) -> np.ndarray:
        sim = lane_sims[i]
        key = (id(sim), float(t[0, 0]), t.shape)
        if cache.get("key") != key:      # lanes of one road are adjacent: one evaluation each
            cache["key"], cache["z"] = key, sim.road.height_m(sim.speed.distance_m(t))
        return cache["z"]

    if runs[0].controller.is_constant:
        commands = {"currents_a": [run.controller.command_a for run in runs]}
    else:
        commands = {"currents_a": None, "controllers": [controller_of(run.controller) for run in runs]}
    out = simulate_batch(params, heights, control_period_s=dt, substeps=substeps, n_steps=n,
                         fields=kernel.OUT_FIELDS, workers=1, check_finite=False, **commands)
    t_grid = road_time_grid(0, n, dt, substeps)
    trajectories = []
    for lane, (run, sim) in enumerate(zip(runs, lane_sims)):
        record = np.empty((n + 1, kernel.N_OUT))
        record[0] = sim.values                      # the sample at rest, before the first period
        for j, name in enumerate(kernel.OUT_FIELDS):
            record[1:, j] = out[name][lane]
        record[:, _STAMP_COLUMNS] = sample_stamps(0, t_grid, sim.speed.distance_m(t_grid), sim.speed)
        trajectories.append(Trajectory.from_values(record, params.name, run.scenario.name))
    return trajectories


def run_stepped(run: RunSpec) -> Trajectory:
    """A run through the stepped loop (a control law, or any run of an FE plant).

    Parameters
    ----------
    run : RunSpec
        The run; a law is built fresh from its setting.

    Returns
    -------
    Trajectory
        The run's trajectory (:func:`suspension_sim.runner.run_offline`).
    """
    c = run.controller
    if c.is_constant:
        current_a = c.command_a
        controller = lambda sample: current_a      # noqa: E731
    else:
        controller = controller_of(c)
    return run_offline(run.scenario, controller, params=plant_of(run))


def factor_row(run: RunSpec) -> dict[str, Any]:
    """The run's factor columns: :data:`.store.FACTOR_COLUMNS` and its ``ctrl.*`` and ``scale.*`` factors.

    Parameters
    ----------
    run : RunSpec
        The run.

    Returns
    -------
    dict of str to object
        ``speed_kph`` in km/h; ``family``, ``family_value``, ``passive`` of a passive member.
    """
    sc = run.scenario
    c = run.controller
    row: dict[str, Any] = {
        "run_key": run.key, "run_index": run.index,
        "controller": c.label, "strategy": c.strategy, "controller_preset": c.preset, "current_a": c.current_a,
        "family": c.family, "family_value": c.family_value, "passive": bool(c.family),
        "plant": run.plant.label, "plant_preset": run.plant.preset,
        "road": sc.name, "road_group": run.road.group,
        "road_type": sc.road.get("type", "flat"), "road_class": sc.road.get("iso_class") if
        sc.road.get("type") == "iso8608" else None, "bump": sc.road.get("standard_bump") if
        sc.road.get("type") == "standard_bump" else None, "speed_kph": sc.speed_mps * 3.6,
        "road_seed": sc.seed, "duration_s_planned": sc.duration_s,
    }
    row.update({f"ctrl.{k}": _scalar(v) for k, v in c.factors})
    row.update({f"scale.{k}": v for k, v in run.plant.scales})
    return row


def result_row(run: RunSpec, traj: Trajectory, stress: StressSpec) -> dict[str, Any]:
    """The run's factors, every metric of :func:`compute_metrics`, ``zeta_eq``, the stress summary, status ``ok``.

    Parameters
    ----------
    run : RunSpec
        The run.
    traj : Trajectory
        Its trajectory.
    stress : StressSpec
        Component and mode of the stress summary.

    Returns
    -------
    dict of str to object
        One result row: :func:`factor_row`, the metrics of :data:`.metrics.METRIC_INFO`, ``zeta_eq`` (the run's
        energy-equivalent damping ratio, :func:`.equivalent_damping.equivalent_damping_ratio`; NaN on an FE
        corner), ``stress_component`` and :data:`.stress.corners.SUMMARY_COLUMNS` (``peak_von_mises_pa`` in
        Pa, ``fatigue_damage_per_event`` per run, ``fatigue_damage_per_km`` in 1/km where the run stands for a road
        (:func:`.stress.postprocess.damage_basis_of`, else NaN), the others dimensionless), ``status`` ``"ok"``
        and an empty ``error``.

    Raises
    ------
    NonFiniteStateError
        If the trajectory holds a non-finite plant state (whichever path produced it).
    """
    params = plant_of(run)
    sc = run.scenario
    check_finite_record(np.column_stack([traj[f] for f in kernel.OUT_FIELDS]), kernel.OUT_FIELDS,
                        f"{run.controller.label} on {run.plant.label}, {sc.name}", sc.control_period_s)
    row = factor_row(run)
    row.update(compute_metrics(traj.columns, **metric_references(params)))
    row["zeta_eq"] = (equivalent_damping_ratio(traj.columns, params) if isinstance(params, QuarterCarParams)
                      else math.nan)      # defined on the quarter car's body mode
    row["stress_component"] = stress.component
    row.update(point_summary(analyse(stress_component(stress.component), traj.columns, stress.mode)))
    row.update(status=STATUS_OK, error="")
    return row


def failed_row(run: RunSpec, error: BaseException) -> dict[str, Any]:
    """The row of a run that stopped with a :class:`ParameterError`: its factors, status ``failed``, the error.

    Parameters
    ----------
    run : RunSpec
        The run.
    error : BaseException
        What it stopped with (e.g. :class:`~suspension_sim.nonfinite.NonFiniteStateError`).

    Returns
    -------
    dict of str to object
        :func:`factor_row` (:func:`.vehicle.vehicle_factor_row` of a vehicle run) with ``status`` ``"failed"`` and
        ``error`` the message on one line; no metric.
    """
    factors = vehicle_factor_row(run) if isinstance(run, VehicleRunSpec) else factor_row(run)
    return {**factors, "status": STATUS_FAILED, "error": " ".join(str(error).split())}


def _scalar(value: Any) -> Any:
    """A factor value as one table cell (a list, e.g. FEB's band edges, as text)."""
    return ", ".join(map(str, value)) if isinstance(value, (list, tuple)) else value


def run_chunk(runs: Sequence[RunSpec], stress: StressSpec) -> list[dict[str, Any]]:
    """Result rows of a chunk of runs, in the chunk's order.

    Parameters
    ----------
    runs : sequence of RunSpec or VehicleRunSpec
        The chunk; its batchable runs go through the batched plant, the others through the stepped loop. A chunk
        of vehicle runs (:mod:`.vehicle`, all of them) goes through :func:`.vehicle.vehicle_result_row`.
    stress : StressSpec
        Component and mode of the stress summary.

    Returns
    -------
    list of dict
        One :func:`result_row` per run.
    """
    if runs and isinstance(runs[0], VehicleRunSpec):
        return [{**vehicle_result_row(run, stress), "status": STATUS_OK, "error": ""} for run in runs]
    return [result_row(run, traj, stress) for run, traj in zip(runs, trajectories(runs))]


def trajectories(runs: Sequence[RunSpec]) -> list[Trajectory]:
    """The runs' trajectories, in order: the batchable ones batched (:func:`run_group`), the rest stepped.

    Parameters
    ----------
    runs : sequence of RunSpec
        Any runs (their ``index`` need not be unique, as in a tuning population).

    Returns
    -------
    list of Trajectory
        One per run, the same numbers as :func:`run_stepped` of each, bit for bit.
    """
    batched: dict[int, Trajectory] = {}
    for group in batch_groups(run for run in runs if batchable(run)):
        batched.update(zip(map(id, group), run_group(group)))
    return [batched.pop(id(run)) if id(run) in batched else run_stepped(run) for run in runs]


def batch_groups(runs: Iterable[RunSpec], size: int = MAX_GROUP_RUNS) -> list[list[RunSpec]]:
    """Runs that can share one batched call: same effective plant (damper included), timing and kind, at most ``size``.

    Parameters
    ----------
    runs : iterable of RunSpec
        Batchable runs.
    size : int, optional
        Most runs per group.

    Returns
    -------
    list of list of RunSpec
        Groups of one plant definition, control period, substep count and step count, either passive (open-loop
        lanes) or control laws (closed-loop lanes), runs in input order.
    """
    groups: dict[tuple, list[RunSpec]] = {}
    for run in runs:
        sc = run.scenario
        key = (definition_digest(run.effective_plant.definition()), sc.control_period_s, sc.substeps, sc.n_steps,
               run.controller.is_constant)
        groups.setdefault(key, []).append(run)
    return [g[i:i + size] for g in groups.values() for i in range(0, len(g), size)]
