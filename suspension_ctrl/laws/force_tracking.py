"""What the force-tracking laws share: a desired damper force turned into a current by the ECU's damper model.

Each law computes, per step, the force it wants between body and wheel (tension positive,
SPEC sec. 1 ``F_d``: positive pulls the body down and the wheel up); the inverse model of
:mod:`suspension_ctrl.damper_model` gives the current that makes it (minimum current where
the damper cannot push, clipped to ``[i_min_a, i_max_a]``), optionally through the inverse
coil lag. The command is continuous: mode SOFT or HARD only where it is at a limit.
``switching_function`` carries the desired force [N] (before the passivity switch and
the clip); ``body_velocity_estimate_mps`` the body velocity the law used.
"""
from __future__ import annotations

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from ..damper_model import LagInverse
from ..ecu_model import SPECS as ECU_SPECS, CornerModel, corner_model
from .base import CURRENT_SPECS, Law

FORCE_SPECS = CURRENT_SPECS + BODY_SPECS + ECU_SPECS


class ForceLaw(Law):
    """Subclasses give the gains of their desired force (:meth:`force_weights`) and say what they read.

    The kernel (``law_kernels._force_tracking``) forms the force from the signals and the
    gains, by the law: ``c_sky zs' - c_gnd zu'`` (continuous Skyhook, Groundhook, hybrid), the
    LQR's weighted sum, PDD's ``-k z_def``.

    ``body_velocity``: whether they need zs' (band-limited integration of ``a_s_mps2``, or
    ``v_s_mps`` with ``use_true_velocity``; NaN otherwise); ``wheel_velocity``: whether they
    need zu' (``zs' - z_def'``, or ``v_u_mps``); ``reads``: the other signals.
    """

    specs = FORCE_SPECS
    body_velocity = True
    wheel_velocity = False
    reads = ("z_def_m", "v_def_mps")     # the deflection sensor

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self.corner: CornerModel = corner_model(values)
        self.damper = self.corner.damper(self.i_soft_a, self.i_hard_a, values["ecu.force_scale"])
        t90_s = self.corner.lag_t90_s * values["ecu.lag_scale"]
        self._lag = (pool.get(("coil_lag", t90_s, dt_s, self.i_soft_a, self.i_hard_a),
                              lambda: LagInverse(t90_s, dt_s, self.i_soft_a, self.i_hard_a))
                     if values["ecu.compensate_lag"] else None)
        self._body = BodyMotion(values, dt_s, pool) if self.body_velocity else None
        self.true_motion = self._body is not None and self._body.true_motion
        wheel = ("v_u_mps",) if self.true_motion and self.wheel_velocity else ()
        self.uses = tuple(dict.fromkeys((self._body.uses if self._body else ()) + wheel + self.reads))

    def force_weights(self) -> list[float]:
        """The gains of the desired force (law_kernels ``L_WEIGHTS``..)."""
        raise NotImplementedError

    def slots(self, place) -> list[float]:
        """Body motion, whether it is read, zu' true, the damper model's po, the lag's (po, so), the gains."""
        body = self._body.slots(place) if self._body is not None else [0.0, -1.0, -1.0, -1.0, -1.0]
        lag = place(self._lag) if self._lag is not None else (-1.0, -1.0)
        return body + [1.0 if self._body is not None else 0.0, 1.0 if self.true_motion and self.wheel_velocity else 0.0,
                       place(self.damper.block)[0], *lag] + self.force_weights()
