"""The flexible FE corner as a stepping plant with the :class:`Simulation` interface.

Sprung body = the FE model's chassis node, unsprung = the wheel centre. Each control
period runs ``scenario.substeps`` Newmark steps (average acceleration) of the linear
FE structure with the MR damper (along the strut) and the tire lift-off as nonlinear
forces solved implicitly at each step end (plant/kernel.py). Newmark is
unconditionally stable and its error is second order in the step, so 2 substeps per
1 ms period (h = 0.5 ms, ~150 steps per period of the 13 Hz wheel hop) are enough where
the quarter car's RK4 needs 10. Coordinates are from the static equilibrium under
gravity (long-term, relaxed moduli); :meth:`stresses` adds that static preload.
"""
from __future__ import annotations

import numpy as np

from suspension_common.params import ParameterError
from .fe.newmark import NewmarkStepper
from .plant import kernel
from .plant.fe_corner import FECornerParams
from .plant.presets import load_plant_preset
from .scenario import Scenario
from .simulation import Simulation
from .stress.recovery import stress_maps


class FESimulation(Simulation):
    """FE corner plant; same stepping, sampling and checkpoint interface as :class:`Simulation`.

    The state vector is [u, v, a, q..., current] on the model's free DOFs (Newmark
    displacements, velocities, accelerations, viscoelastic branch forces).
    """

    _STATE_DOC = "Newmark u, v, a, branch forces q on the free DOFs, then the current"

    def __init__(self, scenario: Scenario, params: FECornerParams | None = None):
        params = params if params is not None else load_plant_preset(scenario.plant)
        if not isinstance(params, FECornerParams):
            raise ParameterError(f"plant '{scenario.plant}' is a quarter-car preset; FESimulation needs an FE corner "
                                 "preset (one with 'model'); use make_simulation()")
        model = self.model = params.model
        free = model.free_dofs
        n = len(free)
        h = scenario.control_period_s / scenario.substeps
        A, B = NewmarkStepper.from_model(model, h).transition_matrices()
        index = {int(d): k for k, d in enumerate(free)}
        i_c, i_w = (index[model.dof(node, "v")] for node in (params.chassis_node, params.wheel_node))
        D_all, strut_rate = params.strut_axis()
        D = D_all[free]
        unit_w = np.zeros(n)
        unit_w[i_w] = 1.0
        # Nodal forces of g = (-tension, tire correction): tension F pulls the strut ends
        # together, i.e. nodal force -F D^T (D = de/du); the correction acts up on the wheel.
        G = np.column_stack([D, unit_w])
        self._A = np.ascontiguousarray(A)
        self._b_road = B @ (params.tire_rate_n_per_m * unit_w)
        self._BG = np.ascontiguousarray(B @ G)
        self._P = np.zeros((3, A.shape[0]))
        self._P[0, :n], self._P[1, n:2 * n], self._P[2, i_w] = D, D, 1.0
        self._S = self._P @ self._BG
        self._m_row = model.reduce(model.mass())[i_c].toarray().ravel()
        self._geo = np.zeros(kernel.N_GEO)
        self._geo[[kernel.G_N_FREE, kernel.G_CHASSIS, kernel.G_WHEEL]] = n, i_c, i_w
        self._geo[kernel.G_STRUT_RATE] = strut_rate
        self._geo[kernel.G_MOTION_RATIO] = self._motion_ratio(D_all, i_c, i_w, free)
        self._n_state = A.shape[0]
        self._n_free = n
        # Static preload (gravity, relaxed) for the stresses; the dynamic state is relative to it.
        gravity = -params.gravity_mps2 * (model.mass() @ model.rigid_body_vector("v"))
        self._u_static = model.static(gravity, modulus="relaxed")[free]
        self._maps = stress_maps(model, params.stress_points).restricted(free) if params.stress_points else None
        super().__init__(scenario, params)

    def _motion_ratio(self, D_all: np.ndarray, i_c: int, i_w: int, free: np.ndarray) -> float:
        """Strut elongation per unit z_def under a static load pair between chassis and wheel."""
        model = self.model
        f = np.zeros(model.n_dof)
        f[free[i_w]], f[free[i_c]] = 1.0, -1.0
        u = model.static(f, modulus="relaxed")
        return float((D_all @ u) / (u[free[i_c]] - u[free[i_w]]))

    # --- stepping ---------------------------------------------------------------------
    def stresses(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """(point names, axial, bending, shear, von Mises [Pa]) at the preset's recovery points.

        For the current sample, static preload included; None without recovery points.
        """
        if self._maps is None:
            return None
        s = self._maps.recover(self._u_static + self._y[:self._n_free])
        return self._maps.names, s["axial"], s["bending"], s["shear"], s["von_mises"]

    def fe_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Read-only (u, v, a) on the model's free DOFs (``model.free_dofs`` order), from equilibrium."""
        n = self._n_free
        views = tuple(self._y[k * n:(k + 1) * n].view() for k in range(3))
        for v in views:
            v.flags.writeable = False
        return views

    # --- internals --------------------------------------------------------------------
    def _rest_state(self, current_a: float) -> np.ndarray:
        y = np.zeros(self._n_state + 1)
        y[-1] = current_a
        return y

    def _evaluate(self, command_a: float) -> None:
        i = self._block_index(self._k)    # (re)computes the block the arguments read
        kernel.fe_evaluate(self._y, command_a, self._rows, self._stamps, i, self._P,
                           self._m_row, self._geo, self._p, self._out)

    def _step_kernel(self, y: np.ndarray, command_a: float, i: int, out: np.ndarray) -> int:
        """The FE period (Newmark steps, clamped and counted like the quarter car's)."""
        return kernel.fe_step(y, command_a, self._rows, self._stamps, i, self._A, self._b_road, self._BG, self._P,
                              self._S, self._m_row, self._geo, self._p, self._n_sub, self._h, out)
