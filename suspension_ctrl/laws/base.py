"""What every law shares: the current limits, the fail-safe current and the two-state output."""
from __future__ import annotations

from suspension_common.params import ParameterError, ParamSpec

from ..estimator_pool import EstimatorPool
from ..law_kernels import LAW_IDS

CURRENT_SPECS = (
    ParamSpec("i_min_a", 0.0, "soft current I_min", min=0.0, max=10.0, unit="A"),
    ParamSpec("i_max_a", 2.5, "hard current I_max", min=0.0, max=10.0, unit="A"),
    ParamSpec("failsafe_current_a", 1.25,
              "current commanded while measurements are invalid (NaN/inf/missing); within [i_min_a, i_max_a]",
              min=0.0, max=10.0, unit="A"),
)


def check_current_within(name: str, value: float, values: dict) -> float:
    """``value`` must lie in [i_min_a, i_max_a] of the same parameter set."""
    lo, hi = values["i_min_a"], values["i_max_a"]
    if not lo <= value <= hi:
        raise ParameterError(f"{name} = {value} A is out of range; it must lie in [i_min_a, i_max_a] = [{lo}, {hi}] A")
    return value


class Law:
    """A control law: its parameters, validated, packed into the slots of its compiled step.

    The step itself is :func:`suspension_ctrl.law_kernels.controller_step` (dispatching on
    :attr:`law_id`), called by the fail-safe :class:`~suspension_ctrl.failsafe.Controller`.
    Subclasses set ``name``, ``specs`` (their ParamSpecs) and, per instance, ``uses`` (the
    Measurements fields they read, which the fail-safe wrapper checks before each step),
    ``true_motion`` (whether the true body/wheel motion must be read from the state) and
    :meth:`slots`.
    """

    name = ""
    specs: tuple[ParamSpec, ...] = CURRENT_SPECS
    uses: tuple[str, ...] = ()
    true_motion = False

    def __init__(self, values: dict, dt_s: float, pool: EstimatorPool):
        if not values["i_min_a"] < values["i_max_a"]:
            raise ParameterError(f"i_min_a = {values['i_min_a']} A, i_max_a = {values['i_max_a']} A are not allowed; "
                                 "i_min_a < i_max_a is required")
        self.i_soft_a = values["i_min_a"]
        self.i_hard_a = values["i_max_a"]
        self.failsafe_current_a = check_current_within("failsafe_current_a", values["failsafe_current_a"], values)

    @property
    def law_id(self) -> int:
        """The law's id in :data:`suspension_ctrl.law_kernels.LAW_IDS`."""
        return LAW_IDS[self.name]

    def slots(self, place) -> list[float]:
        """The law's own parameter slots (law_kernels ``L_*``); ``place(block) -> (po, so)`` lays out a component."""
        return []
