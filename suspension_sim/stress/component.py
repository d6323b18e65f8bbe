"""A component model for stress: FE model + load channels + recovery points + material.

Read from the ``component`` mapping of a config/fe/ model file. Each load channel sums
recorded state fields (e.g. spring_force_n + damper_force_n), scales them (lever ratio,
sign, direction cosine) and applies the result at one node DOF, on top of a constant
static preload (the share of vehicle weight the channel carries at rest).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Mapping

import numpy as np

from ..fe.loader import build_model, read_model_file
from ..fe.model import DIRECTIONS, FrameModel
from suspension_common.params import ParameterError, check_choice, check_finite, require
from .fatigue import SNCurve, sn_curve_for
from .materials import Material, get_material
from .recovery import StressMaps, recovery_points_from_params, stress_maps


@dataclass(frozen=True)
class LoadChannel:
    """A recorded force (the sum of ``fields`` times ``scale``) applied at a node DOF, over a static preload."""

    name: str
    node: str
    direction: str
    fields: tuple[str, ...]
    scale: float
    static_n: float

    def force_history(self, history: Mapping[str, np.ndarray]) -> np.ndarray:
        """Dynamic force [N] of this channel for every sample of a recorded history."""
        missing = [f for f in self.fields if f not in history]
        if missing:
            raise ParameterError(f"load '{self.name}' needs field(s) {', '.join(missing)}; "
                                 f"the history has: {', '.join(sorted(history))}")
        return self.scale * sum(np.asarray(history[f], dtype=float) for f in self.fields)


@dataclass
class ComponentModel:
    """A component's FE model with its load channels, stress recovery maps, material and S-N curve."""

    name: str
    model: FrameModel
    loads: list[LoadChannel]
    maps: StressMaps
    material: Material
    sn_curve: SNCurve
    # preloaded(): the variants made so far, by preload factor (each keeps its unit solutions)
    _preloaded: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def preloaded(self, body_load_n: float) -> "ComponentModel":
        """The component with each channel's static preload ``scale x body_load_n`` [N]; made once per load.

        A vehicle study analyses every run's corners at the same few loads (front and rear): the
        variant, and so its :attr:`unit_solutions`, is reused, not solved again per run.
        """
        key = float(body_load_n)
        if key not in self._preloaded:
            self._preloaded[key] = replace(self, loads=[replace(ch, static_n=ch.scale * key) for ch in self.loads])
        return self._preloaded[key]

    def load_matrix(self) -> np.ndarray:
        """(n_dof x n_loads): unit force of each channel at its node DOF."""
        P = np.zeros((self.model.n_dof, len(self.loads)))
        for k, ch in enumerate(self.loads):
            P[self.model.dof(ch.node, ch.direction), k] = 1.0
        return P

    def static_forces(self) -> np.ndarray:
        """Static preload [N] of each channel."""
        return np.array([ch.static_n for ch in self.loads])

    @cached_property
    def unit_solutions(self) -> tuple[np.ndarray, np.ndarray]:
        """``(u_static, influence)``: displacements (all DOFs) under the preload and per unit channel force, read-only.

        ``influence`` is n_dof x n_loads. Solved once per component (a model is not changed once built): a study
        analyses every run of one component, and assembling and factorising the stiffness was a sixth of a run's cost.
        """
        P = self.load_matrix()
        solutions = self.model.static(P @ self.static_forces()), self.model.static(P)
        for u in solutions:
            u.flags.writeable = False
        return solutions

    def force_history(self, history: Mapping[str, np.ndarray]) -> np.ndarray:
        """(n_t x n_loads) dynamic channel forces."""
        return np.column_stack([ch.force_history(history) for ch in self.loads])


def load_component(name_or_path: str | Path, material: str | None = None,
                   materials_path: str | Path | None = None, fatigue_path: str | Path | None = None) -> ComponentModel:
    """The component of a model file (``fe_model`` plus ``component``); ``material`` overrides the file's."""
    doc = read_model_file(name_or_path)
    model = build_model(doc["fe_model"])
    c = doc.get("component")
    where = f"component '{model.name}'"
    if not isinstance(c, Mapping):
        raise ParameterError(f"{where}: the file has no 'component' mapping (loads, recovery_points, material)")
    loads = []
    for k, p in enumerate(require(c, "loads", where) or []):
        w = f"{where}.loads[{k}]"
        node = require(p, "node", w)
        model.node(node)
        fields = p.get("fields", [])
        fields = (fields,) if isinstance(fields, str) else tuple(fields)
        loads.append(LoadChannel(str(p.get("name", f"load{k}")), node,
                                 check_choice(f"{w}.direction", p.get("direction", "v"), DIRECTIONS), fields,
                                 check_finite(f"{w}.scale", p.get("scale", 1.0)),
                                 check_finite(f"{w}.static_n", p.get("static_n", 0.0))))
    if not loads:
        raise ParameterError(f"{where}.loads is empty; at least one load channel is required")
    points = recovery_points_from_params(model, require(c, "recovery_points", where) or [], f"{where}.recovery_points")
    if not points:
        raise ParameterError(f"{where}.recovery_points is empty; at least one point is required")
    mat = get_material(material or require(c, "material", where), materials_path)
    return ComponentModel(model.name, model, loads, stress_maps(model, points), mat, sn_curve_for(mat, fatigue_path))
