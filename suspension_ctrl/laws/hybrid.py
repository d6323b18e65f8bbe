"""Continuous hybrid Skyhook-Groundhook: a weighted sum of the two ideal dampers, tracked by the MR damper.

Ahmadian and Pare, "A quarter-car experimental analysis of alternative semiactive control
methods", J. Intell. Mater. Syst. Struct. 11(8), 2000::

    F_d = c (alpha zs' - (1 - alpha) zu'),   c = zeta c_crit,   c_crit = 2 sqrt(k_wheel m_s)

``F_d`` tension positive: ``c zs'`` pulls the body against its velocity (Skyhook, a damper
to the sky), ``-c zu'`` the wheel against its own (Groundhook, a damper to the ground);
``alpha = 1`` is pure Skyhook, ``0`` pure Groundhook. The gain is a damping ratio of the
ECU preset's body mode (the same reference as zeta_eq of the passive families), so one
value means the same on every plant. The damper makes the force where it can
(:mod:`.force_tracking`).
"""
from __future__ import annotations

from suspension_common.params import ParamSpec

from .force_tracking import FORCE_SPECS, ForceLaw


def zeta_spec(name: str, gain: str) -> ParamSpec:
    """The damping-ratio parameter ``name`` of the gain ``gain`` (c = zeta 2 sqrt(k_wheel m_s))."""
    symbol = gain.split()[-1]
    return ParamSpec(name, 1.0, f"{gain} as a damping ratio of the body mode: {symbol} = zeta 2 sqrt(k_wheel m_s)",
                     min=0.0, max=10.0)


class HybridLaw(ForceLaw):
    """Reads a_s_mps2, z_def_m, v_def_mps (or v_s_mps, v_u_mps with use_true_velocity)."""

    name = "hybrid"
    specs = FORCE_SPECS + (
        zeta_spec("hybrid.zeta", "gain c"),
        ParamSpec("hybrid.alpha", 0.5, "weight of Skyhook (1) against Groundhook (0)", min=0.0, max=1.0),
    )
    wheel_velocity = True

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self.c_sky_n_s_per_m, self.c_gnd_n_s_per_m = self.gains_n_s_per_m(values)

    def gains_n_s_per_m(self, values) -> tuple[float, float]:
        """(c_sky, c_gnd) at the wheel [N s/m] from the law's parameters."""
        c = values["hybrid.zeta"] * self.corner.critical_damping_n_s_per_m
        alpha = values["hybrid.alpha"]
        return alpha * c, (1.0 - alpha) * c

    def force_weights(self) -> list[float]:
        """[c_sky, c_gnd] of c_sky zs' - c_gnd zu'."""
        return [self.c_sky_n_s_per_m, self.c_gnd_n_s_per_m]
