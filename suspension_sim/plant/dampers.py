"""Dampers behind one interface: linear viscous and the asymmetric MR tanh model.

Both reduce to the kernel's law F = c0 v + k0 x + u fc tanh(c1 v + k1 x) (tension
positive, x and v the strut elongation and its rate), so the integrator has one code
path; a linear damper is c0 = c with the other terms zero. The MR current follows the
command through a first-order lag (:class:`CurrentLag`) and is limited to its range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import ParameterError, check_choice, check_finite, check_nonnegative, require
from . import kernel

MR_TERMS = ("fc", "c0", "c1", "k0", "k1")


@dataclass(frozen=True)
class CurrentLag:
    """First-order lag of the effective current; t90_s is the 90 % rise time.

    Examples
    --------
    After t90 with the command held, the current has covered 90 % of the step:

    >>> round(CurrentLag(t90_s=0.02).step(current_a=0.0, command_a=1.0, dt_s=0.02), 12)
    0.9
    """

    t90_s: float

    def __post_init__(self):
        check_nonnegative("damper.lag_t90_s", self.t90_s, "s")

    @property
    def tau_s(self) -> float:
        """Time constant tau = t90 / ln 10 [s]."""
        return self.t90_s / math.log(10.0)

    def step(self, current_a: float, command_a: float, dt_s: float) -> float:
        """Exact current after dt_s with the command held."""
        if self.tau_s == 0.0:
            return command_a
        return command_a + (current_a - command_a) * math.exp(-dt_s / self.tau_s)


@dataclass(frozen=True)
class MRSide:
    """Parameters of the tanh model for one direction of motion."""

    fc: float   # N/A
    c0: float   # N s/m
    c1: float   # s/m
    k0: float   # N/m
    k1: float   # 1/m

    @classmethod
    def from_params(cls, d: Mapping[str, Any], where: str) -> "MRSide":
        """The side given by a mapping with the MR_TERMS keys (``where`` names it in errors)."""
        return cls(*(check_finite(f"{where}.{t}", require(d, t, where)) for t in MR_TERMS))

    def kernel_terms(self) -> tuple[float, ...]:
        """The terms in the kernel's slot order (c0, k0, fc, c1, k1)."""
        return (self.c0, self.k0, self.fc, self.c1, self.k1)


def _check_current_range(lo: float, hi: float) -> None:
    check_nonnegative("damper.current_min_a", lo, "A")
    if not check_finite("damper.current_max_a", hi) > lo:
        raise ParameterError(f"damper.current_max_a = {hi!r} A is not allowed; "
                             f"it must be > damper.current_min_a = {lo!r} A")


def _pack(p: np.ndarray, ext: tuple, comp: tuple, lag: CurrentLag, lo: float, hi: float) -> None:
    p[kernel.P_DAMPER:kernel.P_DAMPER + 5] = ext
    p[kernel.P_DAMPER + 5:kernel.P_DAMPER + 10] = comp
    p[kernel.P_LAG_TAU] = lag.tau_s
    p[kernel.P_CURRENT_MIN] = lo
    p[kernel.P_CURRENT_MAX] = hi


@dataclass(frozen=True)
class LinearDamper:
    """Passive viscous damper: it takes commands like the MR damper, but the current has no effect.

    It accepts (and clamps) the commands so every controller can drive it.
    """

    damping_n_s_per_m: float
    current_min_a: float = 0.0
    current_max_a: float = 2.5

    def __post_init__(self):
        check_nonnegative("damper.damping_n_s_per_m", self.damping_n_s_per_m, "N s/m")
        _check_current_range(self.current_min_a, self.current_max_a)

    def pack(self, p: np.ndarray) -> None:
        """Write the damper's slots of the kernel parameter array ``p`` (an MR law with c0 only, no lag)."""
        terms = (self.damping_n_s_per_m, 0.0, 0.0, 0.0, 0.0)
        _pack(p, terms, terms, CurrentLag(0.0), self.current_min_a, self.current_max_a)

    def force_n(self, x_m: float, v_mps: float, current_a: float = 0.0) -> float:
        """Force c v [N] (positive resists extension); elongation and current have no effect."""
        return self.damping_n_s_per_m * v_mps


@dataclass(frozen=True)
class MRDamper:
    """Magnetorheological damper: asymmetric tanh law per direction, lagged current, current limits."""

    extension: MRSide
    compression: MRSide
    lag: CurrentLag
    current_min_a: float = 0.0
    current_max_a: float = 2.5

    def __post_init__(self):
        _check_current_range(self.current_min_a, self.current_max_a)

    def pack(self, p: np.ndarray) -> None:
        """Write the damper's slots of the kernel parameter array ``p``."""
        _pack(p, self.extension.kernel_terms(), self.compression.kernel_terms(), self.lag,
              self.current_min_a, self.current_max_a)

    def force_n(self, x_m: float, v_mps: float, current_a: float) -> float:
        """MR force (positive resists extension) at elongation x, rate v and current."""
        p = np.zeros(kernel.N_PARAMS)
        self.pack(p)
        return kernel.damper_force_n(float(x_m), float(v_mps), float(current_a), p)


DAMPER_TYPES = ("linear", "mr")


def damper_from_params(d: Mapping[str, Any]) -> LinearDamper | MRDamper:
    """The damper of a preset's ``damper`` mapping (``type: linear`` or ``mr``), every value checked."""
    kind = check_choice("damper.type", require(d, "type", "damper"), DAMPER_TYPES)
    limits = (check_finite("damper.current_min_a", d.get("current_min_a", 0.0)),
              check_finite("damper.current_max_a", d.get("current_max_a", 2.5)))
    if kind == "linear":
        return LinearDamper(check_finite("damper.damping_n_s_per_m", require(d, "damping_n_s_per_m", "damper")),
                            *limits)
    return MRDamper(MRSide.from_params(require(d, "extension", "damper"), "damper.extension"),
                    MRSide.from_params(require(d, "compression", "damper"), "damper.compression"),
                    CurrentLag(check_finite("damper.lag_t90_s", d.get("lag_t90_s", 0.039))),
                    *limits)
