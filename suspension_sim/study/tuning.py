"""Tuning a controller over a road population with differential evolution.

The cost of a parameter vector is the weighted sum of population means of metrics, each
divided by the same mean of the preset at its own values (so a cost of sum(weights) is
"as good as the preset"), plus a penalty where the mean stroke usage exceeds its limit.
Each objective evaluation (every road of the population on the study's first plant) is
one task, mapped over the study's executor: the same Dask client as the runs.
"""
from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from scipy.optimize import differential_evolution

from suspension_common.params import unflatten
from suspension_ctrl.registry import make_controller
from ..analysis.metrics import compute_metrics
from ..analysis.scenario_matrix import plant_reference
from .design import ControllerSetting, PlantVariant, RoadCase, RunSpec, TuningSpec
from .runs import plant_of, run_stepped

#: Penalty per unit of relative stroke-usage excess: large against costs of order 1.
STROKE_PENALTY = 10.0


def setting_with(base: ControllerSetting, values: Mapping[str, float], label: str) -> ControllerSetting:
    """``base`` with some law parameters replaced (validated by building the law).

    Parameters
    ----------
    base : ControllerSetting
        The setting to start from.
    values : mapping of str to float
        Law parameters to replace (units of each parameter).
    label : str
        Label of the new setting.

    Returns
    -------
    ControllerSetting
        The new setting; its ``factors`` are ``values``.

    Raises
    ------
    ParameterError
        If the law refuses the values.
    """
    params = {**dict(base.params), **values}
    make_controller(base.strategy, params, base.control_period_s)
    return replace(base, label=label, params=tuple(sorted(params.items())), factors=tuple(values.items()))


class Objective:
    """Population means of the metrics of one setting: the task one evaluation runs.

    Parameters
    ----------
    spec : TuningSpec
        The search.
    plant : PlantVariant
        The plant every evaluation runs on.
    roads : sequence of RoadCase
        The population.
    """

    def __init__(self, spec: TuningSpec, plant: PlantVariant, roads: Sequence[RoadCase]):
        self.spec, self.plant, self.roads = spec, plant, list(roads)
        self.names = sorted(spec.ranges)

    def means(self, setting: ControllerSetting) -> dict[str, float]:
        """Population means of the weighted metrics and of ``stroke_usage`` for one setting.

        Parameters
        ----------
        setting : ControllerSetting
            The candidate (or the preset), run on every road of the population.

        Returns
        -------
        dict of str to float
            Mean per metric, in the metric's unit (:data:`.metrics.METRIC_INFO`).
        """
        runs = [RunSpec(0, "", setting, self.plant, road) for road in self.roads]
        static_load_n, stroke_m = plant_reference(plant_of(runs[0]))     # one plant for the population
        rows = [compute_metrics(run_stepped(run).columns, static_load_n=static_load_n, stroke_m=stroke_m)
                for run in runs]
        return {m: float(np.mean([r[m] for r in rows])) for m in (*self.spec.weights, "stroke_usage")}

    def __call__(self, x: np.ndarray) -> dict[str, float]:
        """:meth:`means` of the base setting with the searched parameters (sorted names) set to ``x``."""
        return self.means(setting_with(self.spec.base, dict(zip(self.names, map(float, x))), "candidate"))

    def cost(self, means: Mapping[str, float], reference: Mapping[str, float]) -> float:
        """Weighted sum of ``means / reference`` plus the stroke penalty.

        Parameters
        ----------
        means : mapping of str to float
            Population means of a candidate (:meth:`means`).
        reference : mapping of str to float
            The same means of the preset at its own values.

        Returns
        -------
        float
            Cost [-]; ``sum(weights)`` is as good as the preset, lower is better.
        """
        value = math.fsum(w * means[m] / reference[m] for m, w in self.spec.weights.items())
        limit = self.spec.stroke_usage_max
        return value + STROKE_PENALTY * max(0.0, means["stroke_usage"] - limit) / limit


def tune(spec: TuningSpec, plant: PlantVariant, roads: Sequence[RoadCase], executor, out_dir: Path,
         log=print) -> ControllerSetting:
    """Run (or reuse, when the same search already ran into ``out_dir``) the search.

    Parameters
    ----------
    spec : TuningSpec
        The search.
    plant : PlantVariant
        The plant to tune on (the study's first).
    roads : sequence of RoadCase
        The population when ``spec.roads`` is None.
    executor : InProcessExecutor or DaskExecutor
        Where the evaluations run (one task per candidate).
    out_dir : pathlib.Path
        Existing output folder; gets ``tuning.json`` and ``tuned_<preset>.yaml``.
    log : callable, optional
        Called with each log line.

    Returns
    -------
    ControllerSetting
        The tuned setting, labelled ``"<preset> (tuned)"``.
    """
    roads = spec.roads if spec.roads is not None else list(roads)
    objective = Objective(spec, plant, roads)
    record_path = out_dir / "tuning.json"
    label = f"{spec.base.preset} (tuned)"
    if record_path.is_file():
        record = json.loads(record_path.read_text())
        if record.get("digest") == spec.digest():
            log(f"[study] tuning of {spec.base.preset} already done ({record_path}); reusing it")
            return setting_with(spec.base, record["best"], label)
    reference = executor.map(objective.means, [spec.base])[0]
    names = objective.names
    base = dict(spec.base.params)
    # The preset's values (clipped to the ranges) seed the population: the result is never worse.
    x0 = [min(max(float(base[n]), spec.ranges[n][0]), spec.ranges[n][1]) for n in names]
    result = differential_evolution(Cost(objective, reference), [spec.ranges[n] for n in names],
                                    maxiter=spec.maxiter, popsize=spec.popsize, rng=spec.seed, polish=False,
                                    updating="deferred", workers=executor.map, tol=1e-6, x0=x0)
    best = dict(zip(names, map(float, result.x)))
    record = {"digest": spec.digest(), "preset": spec.base.preset, "best": best, "cost": float(result.fun),
              "reference_cost": objective.cost(reference, reference), "reference_means": reference,
              "evaluations": int(result.nfev), "weights": spec.weights, "stroke_usage_max": spec.stroke_usage_max,
              "roads": len(roads), "plant": plant.label}
    record_path.write_text(json.dumps(record, indent=2) + "\n")
    tuned = setting_with(spec.base, best, label)
    write_preset(tuned, out_dir / f"tuned_{spec.base.preset}.yaml", record)
    log(f"[study] tuned {spec.base.preset}: {', '.join(f'{k} = {v:.6g}' for k, v in best.items())}; cost "
        f"{result.fun:.4f} (preset {record['reference_cost']:.4f}) after {result.nfev} evaluations")
    return tuned


class Cost:
    """The cost of one parameter vector (a task: DE maps it over the executor).

    Parameters
    ----------
    objective : Objective
        Evaluates a parameter vector.
    reference : mapping of str to float
        Population means of the preset at its own values.
    """

    def __init__(self, objective: Objective, reference: Mapping[str, float]):
        self.objective, self.reference = objective, dict(reference)

    def __call__(self, x: np.ndarray) -> float:
        """Cost [-] of the searched parameters (sorted names) set to ``x``."""
        return self.objective.cost(self.objective(x), self.reference)


def write_preset(setting: ControllerSetting, path: Path, record: Mapping[str, Any]) -> Path:
    """A controller preset file (config/controllers form) of ``setting``.

    Parameters
    ----------
    setting : ControllerSetting
        The (tuned) setting.
    path : pathlib.Path
        YAML file to write.
    record : mapping
        The ``tuning.json`` record (roads, plant, cost, weights) for the header comment.

    Returns
    -------
    pathlib.Path
        The file written, usable as a controller preset.
    """
    body = {"strategy": setting.strategy, "control_period_s": setting.control_period_s,
            **unflatten({k: list(v) if isinstance(v, tuple) else v for k, v in setting.params})}
    header = (f"# Tuned by suspension_study --optimize: {setting.preset} over {record['roads']} roads on "
              f"{record['plant']}\n# cost {record['cost']:.6g} (the preset: {record['reference_cost']:.6g}), "
              f"weights {record['weights']}, stroke usage <= {record['stroke_usage_max']}\n")
    path.write_text(header + yaml.safe_dump({"controller": {"ros__parameters": body}}, sort_keys=False))
    return path
