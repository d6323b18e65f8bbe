"""Stress recovery at named points of frame elements: a linear map from nodal displacements.

Each point lies on one element at a distance from its first node and on a fibre at
``y`` from the neutral axis (local y, +c = "top", -c = "bottom"). With local end
forces f = k T u_e on the element (no span load on components), the section forces
at distance x are N = f[3] (tension positive), V = f[1], M = f[1] x - f[2] (sagging
positive), so axial N/A, bending -M y / I and shear are rows of matrices acting on u:
cheap enough to evaluate every time step. The transverse shear stress follows the
parabola tau(y) = tau_max (1 - (y/c)^2), tau_max = (shear_stress_factor) V / A: exact
for a solid rectangle, a fair fit for tubes, and zero at the extreme fibres where the
bending stress peaks (so the von Mises there is the bending stress itself).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..fe.model import FrameModel
from suspension_common.params import ParameterError, check_choice, check_range, require
from .equivalent import signed_von_mises, von_mises_beam

STRESS_KINDS = ("axial", "bending", "shear")


@dataclass(frozen=True)
class RecoveryPoint:
    """A point where stresses are recovered: an element, a distance along it, a fibre offset."""

    name: str
    element: int      # index into model.elements
    x_m: float        # distance from the element's first node
    y_m: float        # fibre offset from the neutral axis (local y)


@dataclass
class StressMaps:
    """Per-kind (n_points x n_dof) matrices: stress [Pa] = map @ u."""

    points: list[RecoveryPoint]
    axial: np.ndarray
    bending: np.ndarray
    shear: np.ndarray

    @property
    def names(self) -> list[str]:
        """The points' names, in row order."""
        return [p.name for p in self.points]

    def recover(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Stresses for u (n_dof) or a history (n_t x n_dof): axial, bending, shear, normal, von_mises."""
        u = np.asarray(u, dtype=float)
        out = {k: u @ getattr(self, k).T for k in STRESS_KINDS}
        return complete_stresses(out)

    def restricted(self, dofs: np.ndarray) -> "StressMaps":
        """The maps acting on a DOF subset (e.g. the free DOFs of a Newmark state)."""
        return StressMaps(self.points, self.axial[:, dofs], self.bending[:, dofs], self.shear[:, dofs])


def complete_stresses(s: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Add normal = axial + bending, von Mises and its signed form to axial/bending/shear."""
    out = dict(s)
    out["normal"] = out["axial"] + out["bending"]
    out["von_mises"] = von_mises_beam(out["normal"], out["shear"])
    out["signed_von_mises"] = signed_von_mises(out["normal"], out["shear"])
    return out


def recovery_points_from_params(model: FrameModel, items: Sequence[Mapping[str, Any]],
                                where: str) -> list[RecoveryPoint]:
    """``{name, member, at: 0..1 along the member, fibre: top|bottom|neutral or y_m}``."""
    points = []
    for k, p in enumerate(items):
        w = f"{where}[{k}]"
        name = str(require(p, "name", w))
        member = check_choice(f"{w}.member", require(p, "member", w), model.groups)
        at = check_range(f"{w}.at", p.get("at", 0.0), 0.0, 1.0)
        idx = model.groups[member]
        lengths = np.array([model.elements[i].length_m for i in idx])
        s = at * lengths.sum()
        e_pos = min(int(np.searchsorted(np.cumsum(lengths), s, side="left")), len(idx) - 1)
        x = s - (np.cumsum(lengths)[e_pos] - lengths[e_pos])
        el = model.elements[idx[e_pos]]
        if "y_m" in p:
            y = check_range(f"{w}.y_m", p["y_m"], -el.section.fibre_m, el.section.fibre_m, "m")
        else:
            fibre = check_choice(f"{w}.fibre", p.get("fibre", "top"), ("top", "bottom", "neutral"))
            y = {"top": 1.0, "bottom": -1.0, "neutral": 0.0}[fibre] * el.section.fibre_m
        points.append(RecoveryPoint(name, idx[e_pos], float(np.clip(x, 0.0, el.length_m)), y))
    if len({p.name for p in points}) != len(points):
        raise ParameterError(f"{where}: recovery point names must be unique")
    return points


def stress_maps(model: FrameModel, points: Sequence[RecoveryPoint]) -> StressMaps:
    """The linear maps from the model's displacements to axial, bending and shear stress at ``points``."""
    n = len(points)
    maps = {k: np.zeros((n, model.n_dof)) for k in STRESS_KINDS}
    for r, p in enumerate(points):
        e = model.elements[p.element]
        F = e.end_force_map()
        sec = e.section
        maps["axial"][r, e.dofs] = F[3] / sec.area_m2
        moment = F[1] * p.x_m - F[2]
        maps["bending"][r, e.dofs] = -moment * p.y_m / sec.inertia_m4
        shape = 1.0 - (p.y_m / sec.fibre_m) ** 2
        maps["shear"][r, e.dofs] = shape * sec.shear_stress_factor * F[1] / sec.area_m2
    return StressMaps(list(points), maps["axial"], maps["bending"], maps["shear"])
