"""The vehicle linearised about static equilibrium: M^-1 K and M^-1 C from the plant kernel itself.

Central differences of the kernel's accelerations in q and q' (springs, bars and tires
are linear, so the stiffness part is exact to rounding; a table spring gives its slope at the
corner's static point, the mean of two where that is a breakpoint; a damper's slope across
v = 0 is the mean of its extension and compression slopes). The modes of M^-1 K are the body's
heave, pitch and roll and the four wheel hops, coupled as the geometry couples them.
"""
from __future__ import annotations

import numpy as np

from ..plant import kernel
from .params import VehicleParams

_STEP = 1e-6     # m, rad (m/s, rad/s for the rates): far inside every linear zone, far above rounding


def linearised(params: VehicleParams, current_a: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(M^-1 K, M^-1 C), each (7, 7) over q = [heave, pitch, roll, z_u FL FR RL RR] at rest.

    ``current_a``: every corner's damper current (default: each damper's lowest).
    """
    pv, pc = params.kernel_arrays()
    cur = params.current_ranges_a[:, 0].copy() if current_a is None else np.full(kernel.N_CORNERS, float(current_a))
    zeros4 = np.zeros(kernel.N_CORNERS)
    acc = np.zeros(kernel.N_VEHICLE_DOF)
    f = np.zeros((kernel.N_CORNERS, kernel.N_CORNER_FORCES))

    def accel(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        kernel.vehicle_accelerations(q, qd, cur, zeros4, zeros4, 0.0, 0.0, pv, pc, acc, f)
        return acc.copy()

    n = kernel.N_VEHICLE_DOF
    stiffness, damping = np.empty((n, n)), np.empty((n, n))
    zero = np.zeros(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = _STEP
        stiffness[:, j] = -(accel(e, zero) - accel(-e, zero)) / (2.0 * _STEP)
        damping[:, j] = -(accel(zero, e) - accel(zero, -e)) / (2.0 * _STEP)
    return stiffness, damping


def natural_frequencies_hz(params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """(undamped natural frequencies [Hz] ascending, mode shapes as columns) of the linearised vehicle."""
    stiffness, _ = linearised(params)
    lam, vec = np.linalg.eig(stiffness)
    order = np.argsort(lam.real)
    return np.sqrt(lam.real[order]) / (2.0 * np.pi), vec.real[:, order]
