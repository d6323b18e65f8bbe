"""Dampers behind one interface: linear (rebound/compression), digressive valved, and the MR tanh model.

All reduce to the kernel's one law (:func:`kernel.damper_force_n`, tension positive, x and
v the strut elongation and its rate), per direction of motion:

    F = c0 v + k0 x + u fc tanh(c1 v + k1 x) + dc clip(v, -v_knee, v_knee)

so the integrator has one code path and a passive damper runs wherever the MR damper does.
A linear damper is c0 = c of its side; a valved one c0 = high-speed slope, dc = bleed -
high-speed slope at its knee. Passive dampers take and clamp commands like the MR damper
(every controller can drive them) but the current has no effect. The MR current follows
the command through a first-order lag (:class:`CurrentLag`) and is limited to its range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import (ParameterError, ParamSpec, check_choice, check_finite, check_nonnegative,
                                      check_range, require)
from . import kernel

MR_TERMS = ("fc", "c0", "c1", "k0", "k1")
# Physical ranges, checked when a damper is built (see springs.py: a value outside is no vehicle's).
KNEE = ParamSpec("knee_mps", 0.13, "blow-off knee of a valved damper. 1 mm/s to 10 m/s: dampers are specified "
                 "on a dyno at 0.05-1.5 m/s", min=1e-3, max=10.0, unit="m/s")
#: Every viscous slope (MR c0, linear rebound/compression, valved bleed and high-speed).
DAMPING = ParamSpec("damping_n_s_per_m", 1500.0, "a damper's force-velocity slope. 1e6 N s/m: ten times the "
                    "stiffest vehicle damper's (heavy truck ~1e5 N s/m; the sedan's MR c0 6.4e3)", min=0.0, max=1e6,
                    unit="N s/m")
#: The MR tanh model's terms (SPEC sec. 2; the sedan's values in brackets).
MR_TERM_SPECS = {
    "fc": ParamSpec("fc", 1355.3, "yield force per ampere [1355]. 1e5 N/A: 250 kN at 2.5 A, beyond any vehicle "
                    "MR damper", min=0.0, max=1e5, unit="N/A"),
    "c0": DAMPING,
    "c1": ParamSpec("c1", 5.92, "tanh velocity slope [5.9, 53]. 1e4 s/m: saturated within 0.1 mm/s", min=0.0,
                    max=1e4, unit="s/m"),
    "k0": ParamSpec("k0", 0.01, "stiffness term [-5171]. +-1e7 N/m: the coil-spring bound", min=-1e7, max=1e7,
                    unit="N/m"),
    "k1": ParamSpec("k1", 10.56, "tanh displacement slope [10.6, 24]. +-1e4 1/m: saturated within 0.1 mm",
                    min=-1e4, max=1e4, unit="1/m"),
}


def check_term(name: str, value: Any, spec: ParamSpec) -> float:
    """``value`` of the damper term ``name`` within ``spec``'s physical range."""
    return check_range(name, value, spec.min, spec.max, spec.unit)
#: Keys of one side of a valved damper (``damper.rebound`` / ``damper.compression``).
VALVED_TERMS = ("bleed_n_s_per_m", "knee_mps", "high_speed_n_s_per_m")
#: Current range of a preset that does not give one (the MR damper of SPEC sec. 2).
DEFAULT_CURRENT_RANGE_A = (0.0, 2.5)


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


#: A passive damper follows no current: it packs a lag of zero.
NO_LAG = CurrentLag(0.0)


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
        return cls(*(check_term(f"{where}.{t}", require(d, t, where), MR_TERM_SPECS[t]) for t in MR_TERMS))

    def kernel_terms(self) -> tuple[float, ...]:
        """The side's terms in the kernel's slot order (:data:`kernel.DAMPER_TERMS`), no knee term."""
        return (self.c0, self.k0, self.fc, self.c1, self.k1, 0.0, 0.0)


def _viscous_terms(c_n_s_per_m: float) -> tuple[float, ...]:
    """Kernel terms of a linear side F = c v."""
    return (c_n_s_per_m, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


#: Highest damper current: MR damper coils take 1-5 A.
MAX_CURRENT_A = 100.0


def _check_current_range(lo: float, hi: float) -> None:
    check_range("damper.current_min_a", lo, 0.0, MAX_CURRENT_A, "A")
    if not check_range("damper.current_max_a", hi, 0.0, MAX_CURRENT_A, "A") > lo:
        raise ParameterError(f"damper.current_max_a = {hi!r} A is not allowed; "
                             f"it must be > damper.current_min_a = {lo!r} A")


def _pack(p: np.ndarray, ext: tuple, comp: tuple, lag: CurrentLag, lo: float, hi: float) -> None:
    n = len(kernel.DAMPER_TERMS)
    p[kernel.P_DAMPER:kernel.P_DAMPER + n] = ext
    p[kernel.P_DAMPER + n:kernel.P_DAMPER + 2 * n] = comp
    p[kernel.P_LAG_TAU] = lag.tau_s
    p[kernel.P_CURRENT_MIN] = lo
    p[kernel.P_CURRENT_MAX] = hi


class _Damper:
    """What every damper shares: the current range check, its packing, ``force_n`` through the kernel's law.

    Each damper gives ``kernel_sides()``: (extension terms, compression terms, current lag).
    ``force_n`` evaluates the packed terms, so it is the integrator's value to the bit.
    """

    def __post_init__(self):
        _check_current_range(self.current_min_a, self.current_max_a)

    def pack(self, p: np.ndarray) -> None:
        """Write the damper's slots of the kernel parameter array ``p``."""
        _pack(p, *self.kernel_sides(), self.current_min_a, self.current_max_a)

    def force_n(self, x_m: float, v_mps: float, current_a: float = 0.0) -> float:
        """Strut force [N] (positive resists extension) at elongation x, rate v and current."""
        p = np.zeros(kernel.N_PARAMS)
        self.pack(p)
        return kernel.damper_force_n(float(x_m), float(v_mps), float(current_a), p)


@dataclass(frozen=True, init=False)
class LinearDamper(_Damper):
    """Passive viscous damper with its own rebound (extension) and compression coefficients [N s/m].

    ``LinearDamper(c)`` is the same c both ways. It takes commands like the MR damper (and
    clamps and counts them) so every controller can drive it; the current has no effect.

    Examples
    --------
    Rebound 3000 N s/m, compression 1000 N s/m at +-0.2 m/s:

    >>> d = LinearDamper(3000.0, 1000.0)
    >>> d.force_n(0.0, 0.2), d.force_n(0.0, -0.2), d.damping_n_s_per_m
    (600.0, -200.0, 2000.0)
    """

    rebound_n_s_per_m: float
    compression_n_s_per_m: float
    current_min_a: float
    current_max_a: float
    is_passive = True
    type_name = "linear"

    def __init__(self, rebound_n_s_per_m: float, compression_n_s_per_m: float | None = None,
                 current_min_a: float = DEFAULT_CURRENT_RANGE_A[0], current_max_a: float = DEFAULT_CURRENT_RANGE_A[1]):
        comp = rebound_n_s_per_m if compression_n_s_per_m is None else compression_n_s_per_m
        for name, value in (("rebound_n_s_per_m", rebound_n_s_per_m), ("compression_n_s_per_m", comp)):
            object.__setattr__(self, name, check_term(f"damper.{name}", value, DAMPING))
        object.__setattr__(self, "current_min_a", float(current_min_a))
        object.__setattr__(self, "current_max_a", float(current_max_a))
        self.__post_init__()

    @property
    def damping_n_s_per_m(self) -> float:
        """Mean of rebound and compression [N s/m]: the coefficient of a symmetric damper.

        It is also the symmetric damper that dissipates as much per sinusoidal cycle.
        """
        return 0.5 * (self.rebound_n_s_per_m + self.compression_n_s_per_m)

    def kernel_sides(self) -> tuple[tuple[float, ...], tuple[float, ...], CurrentLag]:
        """c0 per side, no lag."""
        return _viscous_terms(self.rebound_n_s_per_m), _viscous_terms(self.compression_n_s_per_m), NO_LAG


@dataclass(frozen=True)
class ValvedSide:
    """One direction of a digressive valved damper, as specified on a damper dyno.

    Bleed (low-speed) slope up to the blow-off knee, the high-speed slope beyond it:
    |F| = c_bleed |v| for |v| <= v_knee, else c_bleed v_knee + c_high (|v| - v_knee).
    """

    bleed_n_s_per_m: float
    knee_mps: float
    high_speed_n_s_per_m: float

    @classmethod
    def from_params(cls, d: Mapping[str, Any], where: str) -> "ValvedSide":
        """The side given by a mapping with the VALVED_TERMS keys (``where`` names it in errors)."""
        if not isinstance(d, Mapping):
            raise ParameterError(f"{where} = {d!r} is not allowed; a mapping with keys {', '.join(VALVED_TERMS)}"
                                 " is required")
        return cls(check_term(f"{where}.bleed_n_s_per_m", require(d, "bleed_n_s_per_m", where), DAMPING),
                   check_term(f"{where}.knee_mps", require(d, "knee_mps", where), KNEE),
                   check_term(f"{where}.high_speed_n_s_per_m", require(d, "high_speed_n_s_per_m", where), DAMPING))

    def kernel_terms(self) -> tuple[float, ...]:
        """c0 = high-speed slope, dc = bleed - high-speed slope, v_knee (kernel.DAMPER_TERMS order)."""
        high = self.high_speed_n_s_per_m
        return (high, 0.0, 0.0, 0.0, 0.0, self.bleed_n_s_per_m - high, self.knee_mps)


@dataclass(frozen=True)
class ValvedDamper(_Damper):
    """Passive digressive (valved) damper: a :class:`ValvedSide` for rebound and one for compression.

    Takes and clamps commands like :class:`LinearDamper`; the current has no effect.

    Examples
    --------
    Bleed 8000 N s/m to a 0.1 m/s knee, then 2000 N s/m: 800 N at the knee, 1000 N at 0.2 m/s:

    >>> side = ValvedSide(8000.0, 0.1, 2000.0)
    >>> d = ValvedDamper(side, side)
    >>> [round(d.force_n(0.0, v), 9) for v in (0.05, 0.1, 0.2, -0.2)]
    [400.0, 800.0, 1000.0, -1000.0]
    """

    rebound: ValvedSide
    compression: ValvedSide
    current_min_a: float = DEFAULT_CURRENT_RANGE_A[0]
    current_max_a: float = DEFAULT_CURRENT_RANGE_A[1]
    is_passive = True
    type_name = "valved"

    def kernel_sides(self) -> tuple[tuple[float, ...], tuple[float, ...], CurrentLag]:
        """Rebound as the extension side, compression, no lag."""
        return self.rebound.kernel_terms(), self.compression.kernel_terms(), NO_LAG


@dataclass(frozen=True)
class MRDamper(_Damper):
    """Magnetorheological damper: asymmetric tanh law per direction, lagged current, current limits."""

    extension: MRSide
    compression: MRSide
    lag: CurrentLag
    current_min_a: float = DEFAULT_CURRENT_RANGE_A[0]
    current_max_a: float = DEFAULT_CURRENT_RANGE_A[1]
    is_passive = False
    type_name = "mr"

    def kernel_sides(self) -> tuple[tuple[float, ...], tuple[float, ...], CurrentLag]:
        """The two tanh sides and the coil lag."""
        return self.extension.kernel_terms(), self.compression.kernel_terms(), self.lag


Damper = LinearDamper | ValvedDamper | MRDamper
DAMPER_TYPES = ("linear", "valved", "mr")


def passive_note(damper: Damper) -> str:
    """What a run with this damper must say loudly: current commands have no effect on a passive one ('' for MR).

    >>> passive_note(LinearDamper(1500.0))
    'damper is passive (linear): current commands have no effect'
    """
    return f"damper is passive ({damper.type_name}): current commands have no effect" if damper.is_passive else ""


def _linear_from_params(d: Mapping[str, Any], limits: tuple[float, float]) -> LinearDamper:
    """``damping_n_s_per_m`` (both ways) or ``rebound_n_s_per_m`` + ``compression_n_s_per_m``."""
    sides = ("rebound_n_s_per_m", "compression_n_s_per_m")
    given = [k for k in sides if k in d]
    if "damping_n_s_per_m" in d:
        if given:
            raise ParameterError(f"damper.damping_n_s_per_m and damper.{given[0]} are both given; allowed: either "
                                 "damping_n_s_per_m (both directions) or rebound_n_s_per_m + compression_n_s_per_m")
        c = check_finite("damper.damping_n_s_per_m", d["damping_n_s_per_m"])
        return LinearDamper(c, c, *limits)
    if len(given) != 2:
        raise ParameterError("damper (type linear) needs damping_n_s_per_m (both directions) or both "
                             f"rebound_n_s_per_m and compression_n_s_per_m; given: {given or 'neither'}")
    return LinearDamper(*(check_finite(f"damper.{k}", d[k]) for k in sides), *limits)


def damper_from_params(d: Mapping[str, Any]) -> Damper:
    """The damper of a preset's ``damper`` mapping (``type: linear``, ``valved`` or ``mr``), every value checked."""
    kind = check_choice("damper.type", require(d, "type", "damper"), DAMPER_TYPES)
    limits = (check_finite("damper.current_min_a", d.get("current_min_a", DEFAULT_CURRENT_RANGE_A[0])),
              check_finite("damper.current_max_a", d.get("current_max_a", DEFAULT_CURRENT_RANGE_A[1])))
    if kind == "linear":
        return _linear_from_params(d, limits)
    if kind == "valved":
        return ValvedDamper(ValvedSide.from_params(require(d, "rebound", "damper"), "damper.rebound"),
                            ValvedSide.from_params(require(d, "compression", "damper"), "damper.compression"),
                            *limits)
    return MRDamper(MRSide.from_params(require(d, "extension", "damper"), "damper.extension"),
                    MRSide.from_params(require(d, "compression", "damper"), "damper.compression"),
                    CurrentLag(check_finite("damper.lag_t90_s", d.get("lag_t90_s", 0.039))),
                    *limits)


def damper_forces_n(damper: Damper, x_m: Any, v_mps: Any, current_a: Any) -> np.ndarray:
    """The damper's strut force [N] elementwise over broadcast arrays of x, v and current.

    Each value is the damper's own ``force_n`` (the integrator's law to the bit).
    """
    return np.frompyfunc(damper.force_n, 3, 1)(x_m, v_mps, current_a).astype(float)
