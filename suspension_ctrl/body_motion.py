"""Body velocity (and position) for the laws that need them.

Estimated from the body accelerometer by band-limited integration, or read from the plant
when told to.
"""
from __future__ import annotations

from suspension_common.params import ParamSpec

from .estimator_pool import EstimatorPool
from .filters import band_limited_integrator

SPECS = (
    ParamSpec("use_true_velocity", False,
              "read the plant's true body/wheel velocity (v_s_mps, v_u_mps, z_s_m) instead of integrating "
              "the body accelerometer; for studies only, a car has no such sensor"),
    ParamSpec("integrator_cutoff_hz", 0.1,
              "cut-off of the band-limited integrator of the body accelerometer (drift rejection below it)",
              min=0.001, max=10.0, unit="Hz"),
)


class BodyMotion:
    """The law kernels' body-motion slots (``law_kernels.body_motion``): zs' and, ``with_position``, zs."""

    def __init__(self, values: dict, dt_s: float, pool: EstimatorPool, with_position: bool = False):
        self.true_motion = values["use_true_velocity"]
        self._with_position = with_position
        self._velocity = self._position = None
        if self.true_motion:
            self.uses = ("v_s_mps", "z_s_m") if with_position else ("v_s_mps",)
            return
        self.uses = ("a_s_mps2",)
        cutoff_hz = values["integrator_cutoff_hz"]
        self._velocity = pool.get(("integrator", 1, cutoff_hz, dt_s),
                                  lambda: band_limited_integrator(1, cutoff_hz, dt_s))
        self._position = pool.get(("integrator", 2, cutoff_hz, dt_s),
                                  lambda: band_limited_integrator(2, cutoff_hz, dt_s)) if with_position else None

    def slots(self, place) -> list[float]:
        """[true_motion, velocity (po, so), position (po, so) or -1]; ``place(block) -> (po, so)``."""
        if self.true_motion:
            return [1.0, -1.0, -1.0, 0.0 if self._with_position else -1.0, -1.0]
        position = place(self._position) if self._position is not None else (-1.0, -1.0)
        return [0.0, *place(self._velocity), *position]
