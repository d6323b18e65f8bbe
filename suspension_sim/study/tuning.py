"""Tuning a controller over a road population with differential evolution.

The cost of a parameter vector is the weighted sum of population means of metrics, each
divided by the same mean of the preset at its own values (so a cost of sum(weights) is
"as good as the preset"), plus a penalty where the mean stroke usage exceeds its limit.
Each objective evaluation (every road of the population on the study's first plant) is
one task, mapped over the study's executor: the same Dask client as the runs.

A search is identified by :meth:`.design.TuningSpec.digest`: the plant, the roads, the
objective, the bounds, the law and its base parameters, the DE settings and the source
of the code that computes the cost (:func:`code_version`). ``tuning.json`` is reused only
under the same digest. Every finished generation's costs go to :data:`JOURNAL_NAME`
first: an interrupted search resumes from it (DE with the same seed proposes the same
candidates, so the cached costs lead it to exactly the result of an uninterrupted run);
a journal or record of another search is said so and replaced.
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import yaml

from scipy.optimize import differential_evolution

from suspension_common.params import unflatten
from suspension_ctrl.registry import LAWS, make_controller
from ..analysis.metrics import compute_metrics
from ..analysis.scenario_matrix import metric_references
from .design import ControllerSetting, PlantVariant, RoadCase, RunSpec, TuningSpec
from .runs import plant_of, trajectories

#: Penalty per unit of relative stroke-usage excess: large against costs of order 1.
STROKE_PENALTY = 10.0
#: The evaluations of the search under way (JSON lines: a header with the digest, then one per candidate).
JOURNAL_NAME = "tuning_journal.jsonl"
#: Modules whose source defines a tuning's numbers besides the law's own: the plant kernels (all numba
#: physics lives there), the fail-safe wrapper of every law, the metrics of the cost and the cost itself.
CODE_MODULES = ("suspension_sim.plant.kernel", "suspension_ctrl.failsafe", "suspension_sim.analysis.metrics",
                "suspension_sim.analysis.iso2631", __name__)


def _imports_within(module: str, tree: ast.Module) -> set[str]:
    """Modules of the same top-level package that ``module`` imports (absolute or relative)."""
    top, package = module.split(".")[0], module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}" if base else parent
            found.update({base, *(f"{base}.{a.name}" for a in node.names)})
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {name for name in found if name.split(".")[0] == top and _source_file(name) is not None}


def _source_file(module: str) -> Path | None:
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return None
    return Path(spec.origin) if spec is not None and spec.origin and spec.origin.endswith(".py") else None


def code_version(strategy: str) -> str:
    """Hash of the source code that computes a tuning of the law ``strategy``.

    The law's module and what it imports from its package, transitively (its base class,
    estimators, filters), and :data:`CODE_MODULES`: a change to any of them makes a new search.

    Parameters
    ----------
    strategy : str
        A law of suspension_ctrl.

    Returns
    -------
    str
        20 hexadecimal digits (BLAKE2b of the modules' names and source text).
    """
    todo = [*CODE_MODULES, LAWS[strategy].__module__]
    sources: dict[str, bytes] = {}
    while todo:
        module = todo.pop()
        if module in sources:
            continue
        sources[module] = _source_file(module).read_bytes()
        if module.startswith("suspension_ctrl."):      # a law's dependencies; the fixed modules stand alone
            todo.extend(_imports_within(module, ast.parse(sources[module])))
    h = hashlib.blake2b(digest_size=10)
    for module in sorted(sources):
        h.update(module.encode() + b"\0" + sources[module] + b"\0")
    return h.hexdigest()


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
        references = metric_references(plant_of(runs[0]))     # one plant for the population
        rows = [compute_metrics(t.columns, **references) for t in trajectories(runs)]   # the population batched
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
    """Run, resume or reuse the search (reuse: the same search, by digest, already finished in ``out_dir``).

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
        Existing output folder; gets ``tuning.json`` and ``tuned_<preset stem>.yaml`` (and, while the search
        runs, :data:`JOURNAL_NAME`).
    log : callable, optional
        Called with each log line.

    Returns
    -------
    ControllerSetting
        The tuned setting, labelled ``"<preset stem> (tuned)"``.
    """
    roads = spec.roads if spec.roads is not None else list(roads)
    digest = spec.digest(plant, roads)
    name = spec.base.label
    record_path, preset_path = out_dir / "tuning.json", out_dir / f"tuned_{Path(spec.base.preset).stem}.yaml"
    label = f"{name} (tuned)"
    if record_path.is_file():
        record = json.loads(record_path.read_text())
        if record.get("digest") == digest:
            tuned = setting_with(spec.base, record["best"], label)
            if not preset_path.is_file():
                write_preset(tuned, preset_path, record)
            log(f"[study] tuning of {name} already done ({record_path}, digest {digest}); reusing it")
            return tuned
        log(f"[study] {record_path} holds another search (digest {record.get('digest')}, plant "
            f"{record.get('plant')}); tuning {name} on {plant.label} (digest {digest}) replaces it")
    objective = Objective(spec, plant, roads)
    journal = Journal(out_dir / JOURNAL_NAME, digest, executor.map, log)
    reference = journal.reference(lambda: executor.map(objective.means, [spec.base])[0])
    names = objective.names
    base = dict(spec.base.params)
    # The preset's values (clipped to the ranges) seed the population: the result is never worse.
    x0 = [min(max(float(base[n]), spec.ranges[n][0]), spec.ranges[n][1]) for n in names]
    result = differential_evolution(Cost(objective, reference), [spec.ranges[n] for n in names],
                                    maxiter=spec.maxiter, popsize=spec.popsize, rng=spec.seed, polish=False,
                                    updating="deferred", workers=journal.map, tol=1e-6, x0=x0)
    best = dict(zip(names, map(float, result.x)))
    record = {"digest": digest, "preset": spec.base.preset, "best": best, "cost": float(result.fun),
              "reference_cost": objective.cost(reference, reference), "reference_means": reference,
              "evaluations": int(result.nfev), "weights": spec.weights, "stroke_usage_max": spec.stroke_usage_max,
              "roads": len(roads), "plant": plant.label}
    tuned = setting_with(spec.base, best, label)
    write_preset(tuned, preset_path, record)        # before the record: a record always has its preset
    record_path.write_text(json.dumps(record, indent=2) + "\n")
    journal.path.unlink()
    log(f"[study] tuned {name}: {', '.join(f'{k} = {v:.6g}' for k, v in best.items())}; cost "
        f"{result.fun:.4f} (preset {record['reference_cost']:.4f}) after {result.nfev} evaluations")
    return tuned


class Journal:
    """The costs of a search as they are computed, on disk, so that an interrupted search resumes.

    One JSON line holds the digest and the preset's reference means, then one line per
    evaluated candidate. A journal of the same digest is resumed (said in the log), any
    other is replaced (said too). Lines are appended once a generation is evaluated, so an
    interrupt loses at most the generation under way; a line cut short by a kill is dropped.

    Parameters
    ----------
    path : pathlib.Path
        The journal file.
    digest : str
        :meth:`.design.TuningSpec.digest` of the search.
    mapper : callable
        ``mapper(fn, items) -> list`` that evaluates (the executor's ``map``).
    log : callable
        Called with each log line.
    """

    def __init__(self, path: Path, digest: str, mapper: Callable, log: Callable[[str], Any]):
        self.path, self.digest, self.mapper = path, digest, mapper
        self.costs: dict[tuple[float, ...], float] = {}
        self._reference = None
        lines = path.read_text().splitlines() if path.is_file() else []
        entries = []
        for line in lines:
            try:
                entries.append(json.loads(line))
            except json.JSONDecodeError:
                break                                # the write a kill cut short: what follows it is lost too
        if entries and entries[0].get("digest") == digest:
            self._reference = entries[0]["reference"]
            self.costs = {tuple(e["x"]): e["cost"] for e in entries[1:]}
            self._write(entries, "w")                # without a cut line, so that new lines follow whole ones
            done = len(self.costs) + (self._reference is not None)
            log(f"[study] resuming the interrupted tuning (digest {digest}): {done} evaluations "
                f"of {path.name} reused; the same seed gives the same candidates, so the result is that of an "
                "uninterrupted search")
        else:
            if entries:
                log(f"[study] {path.name} is of another search (digest {entries[0].get('digest')}): restarting the "
                    f"tuning from scratch (digest {digest}); its {len(entries) - 1} evaluations are discarded")
            self._write([{"digest": digest, "reference": None}], "w")

    def _write(self, entries: Sequence[Mapping[str, Any]], mode: str) -> None:
        with self.path.open(mode) as fh:
            fh.writelines(json.dumps(e) + "\n" for e in entries)

    def reference(self, compute: Callable[[], dict]) -> dict:
        """The preset's means: from the journal, or ``compute()`` and journalled.

        Parameters
        ----------
        compute : callable
            Evaluates the preset (one task).

        Returns
        -------
        dict of str to float
            :meth:`Objective.means` of the preset.
        """
        if self._reference is None:
            self._reference = compute()
            self._write([{"digest": self.digest, "reference": self._reference}], "w")
        return self._reference

    def map(self, fn: Callable, population: Sequence[np.ndarray]) -> list[float]:
        """Costs of a generation: journalled ones looked up, the others evaluated with ``mapper`` and journalled.

        Parameters
        ----------
        fn : callable
            The cost of one parameter vector (what differential evolution maps).
        population : sequence of numpy.ndarray
            The candidates.

        Returns
        -------
        list of float
            One cost per candidate, in order.
        """
        xs = [tuple(map(float, x)) for x in population]
        todo = [x for x in dict.fromkeys(xs) if x not in self.costs]
        if todo:
            costs = self.mapper(fn, [np.array(x) for x in todo])
            new = {x: float(c) for x, c in zip(todo, costs)}
            self._write([{"x": list(x), "cost": c} for x, c in new.items()], "a")
            self.costs.update(new)
        return [self.costs[x] for x in xs]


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
