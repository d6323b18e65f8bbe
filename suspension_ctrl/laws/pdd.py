"""PDD, power-driven damper (Morselli and Zanasi): the damper cancels the spring as far as it can.

R. Morselli, R. Zanasi, "Control of port Hamiltonian systems by dissipative devices and
its application to improve the semi-active suspension behaviour", Mechatronics 18(7),
2008; as restated in Savaresi, Poussot-Vassal, Spelta, Sename, Dugard, "Semi-Active
Suspension Control Design for Vehicles", Butterworth-Heinemann 2010, sec. 6.3. With
``x = z_def``, the damping ``c_in`` is chosen to bring the power of the whole suspension
force, ``(k x + c_in x') x'``, nearest zero within ``[c_min, c_max]``::

    c_in = c_min      if  k x x' + c_min x'^2 >= 0
    c_in = c_max      if  k x x' + c_max x'^2 <= 0
    c_in = -k x / x'  otherwise

i.e. the desired damper force is ``F_d = -k x`` (tension positive: it cancels the spring's
``k x``, so the body feels no suspension force), made where the damper can (``-k x x' > 0``)
and clipped to what it gives between the minimum and maximum current; elsewhere the
minimum current. It never asks for an active force. Here ``k`` is the ECU preset's wheel
rate and ``[c_min, c_max]`` is the MR damper's force range at the state (inverse model),
so the law needs only the deflection sensor: no body velocity, no integrator.
"""
from __future__ import annotations

from ..ecu_model import SPECS as ECU_SPECS
from .base import CURRENT_SPECS
from .force_tracking import ForceLaw


class PddLaw(ForceLaw):
    """Reads z_def_m and v_def_mps only."""

    name = "pdd"
    specs = CURRENT_SPECS + ECU_SPECS
    body_velocity = False

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self._k_n_per_m = self.corner.wheel_rate_n_per_m

    def force_weights(self) -> list[float]:
        """[k] of -k z_def: the force that cancels the spring's."""
        return [self._k_n_per_m]
