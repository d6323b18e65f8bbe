"""Springs and dashpots between two nodes or from a node to ground.

One class covers COMBIN7-like flexible revolute joints (kx, ky, k_theta in global axes),
axial struts (rate along the line joining the nodes) and the tire (vertical to ground):
each is a 3x3 nodal stiffness/damping block D acting on the relative motion
``d = u_j - u_i`` (``u_i`` = 0 for ground).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Spring:
    """A 3x3 stiffness and damping block on the relative motion of two nodes (or a node and ground)."""

    name: str
    i: int
    j: int | None          # None: node i to ground
    stiffness: np.ndarray  # 3x3 on (u, v, theta) of the relative motion
    damping: np.ndarray    # 3x3, viscous (N s/m, N m s/rad)

    @property
    def dofs(self) -> np.ndarray:
        """Global DOFs the spring acts on: node i's, then node j's (if not ground)."""
        di = np.arange(3 * self.i, 3 * self.i + 3)
        return di if self.j is None else np.r_[di, 3 * self.j:3 * self.j + 3]

    def _expand(self, block: np.ndarray) -> np.ndarray:
        if self.j is None:
            return block
        return np.block([[block, -block], [-block, block]])

    def stiffness_matrix(self) -> np.ndarray:
        """Stiffness on :attr:`dofs` (3x3 to ground, 6x6 between nodes)."""
        return self._expand(self.stiffness)

    def damping_matrix(self) -> np.ndarray:
        """Viscous damping on :attr:`dofs` (3x3 to ground, 6x6 between nodes)."""
        return self._expand(self.damping)


def joint_spring(name: str, i: int, j: int | None, kx: float, ky: float, ktheta: float,
                 cx: float = 0.0, cy: float = 0.0, ctheta: float = 0.0) -> Spring:
    """Flexible revolute joint / bushing (COMBIN7-like) or a node-to-ground support."""
    return Spring(name, i, j, np.diag([kx, ky, ktheta]).astype(float), np.diag([cx, cy, ctheta]).astype(float))


def axial_spring(name: str, i: int, j: int, xy_i: tuple[float, float], xy_j: tuple[float, float],
                 k: float, c: float = 0.0) -> Spring:
    """Strut: rate ``k`` and damping ``c`` along the line from node i to node j."""
    n = np.subtract(xy_j, xy_i).astype(float)
    n /= np.linalg.norm(n)
    nn = np.zeros((3, 3))
    nn[:2, :2] = np.outer(n, n)
    return Spring(name, i, j, k * nn, c * nn)
