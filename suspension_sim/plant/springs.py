"""Suspension springs: constant rate or force-deflection table, and the end stops.

Tables are given the way a spring is measured: compression from static equilibrium
[m] -> force change [N] (positive pushes the strut ends apart). The kernel works with
elongation and tension, so :meth:`TableSpring.kernel_table` flips both.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import ParameterError, ParamSpec, check_choice, check_finite, require
from . import kernel

# Physical ranges of the spring and end-stop values, checked when a plant is built: a value
# outside them is no road vehicle's (typically a typo or a scale gone wrong, e.g. 1e308,
# which the integrator turns into NaN). Bounds are wide on purpose and say where they come from.
SPRING_RATE = ParamSpec(
    "spring.rate_n_per_m", 43200.0, "coil rate at the strut. 1e2 N/m: below any vehicle spring (soft passenger "
    "cars ~1.5e4 N/m at the wheel); 1e7 N/m: the stiffest truck spring (~1e6 N/m at the wheel) seen through a "
    "motion ratio of 0.5 (x4), with margin", min=1e2, max=1e7, unit="N/m")
TABLE_COMPRESSION = ParamSpec(
    "spring.table_compression_m", 0.0, "table compression from equilibrium; +-1 m: beyond any road vehicle's "
    "suspension travel (long-travel off-road ~0.5 m)", min=-1.0, max=1.0, unit="m")
TABLE_FORCE = ParamSpec(
    "spring.table_force_n", 0.0, "table force change; +-1e6 N: 100 t, beyond the load on a mining truck's corner",
    min=-1e6, max=1e6, unit="N")
#: The rebound (ext) and jounce (comp) strokes, in EndStops' field order.
STOP_STROKES = tuple(ParamSpec(
    f"end_stops.stroke_{side}_m", 0.04, f"travel to the {what} stop (contact gap). 0.1 mm: a stop in contact at "
    "rest; 1 m: beyond any road vehicle's suspension travel", min=1e-4, max=1.0, unit="m")
    for side, what in (("ext", "rebound"), ("comp", "jounce")))
STOP_RATE = ParamSpec(
    "end_stops.rate_n_per_m", 1e6, "initial rate of a stop. 1e8 N/m: a steel hard stop, the stiffest contact "
    "(rubber and PU stops 1e4-1e7 N/m)", min=0.0, max=1e8, unit="N/m")
STOP_PROGRESSIVE = ParamSpec(
    "end_stops.progressive_n_per_m3", 0.0, "progressive term of an elastomer stop. 1e12 N/m^3: 1e6 N at 10 mm into "
    "the stop (PU bumpers ~1e8-1e9 N/m^3)", min=0.0, max=1e12, unit="N/m^3")
STOP_DAMPING = ParamSpec(
    "end_stops.damping_n_s_per_m", 0.0, "damping of an elastomer stop while loaded. 1e5 N s/m: ten times a "
    "firm damper's (shipped elastomer 500 N s/m)", min=0.0, max=1e5, unit="N s/m")


@dataclass(frozen=True)
class ConstantRateSpring:
    """Linear coil spring of constant rate [N/m]."""

    rate_n_per_m: float

    def __post_init__(self):
        SPRING_RATE.validate(self.rate_n_per_m)

    def kernel_table(self) -> tuple[None, None]:
        """No table: :func:`kernel.spring_tension_n` uses the rate."""
        return None, None

    def force_n(self, compression_m: float) -> float:
        """Force pushing the ends apart at ``compression_m``."""
        return -kernel.spring_tension_n(-float(compression_m), self.rate_n_per_m, None, None)


@dataclass(frozen=True)
class TableSpring:
    """Spring force by a (compression, force) table, linear in between and beyond its end segments.

    Examples
    --------
    Halfway along the first segment, and 0.05 m beyond each end on its end segment's slope:

    >>> spring = TableSpring((0.0, 0.1, 0.2), (0.0, 2000.0, 5000.0))
    >>> [round(spring.force_n(x), 6) for x in (0.05, 0.25, -0.05)]
    [1000.0, 6500.0, -1000.0]
    """

    compression_m: tuple[float, ...]
    force_n_table: tuple[float, ...]

    def __post_init__(self):
        x = np.array([TABLE_COMPRESSION.validate(v) for v in self.compression_m])
        f = np.array([TABLE_FORCE.validate(v) for v in self.force_n_table])
        if x.size < 2 or x.size != f.size:
            raise ParameterError(
                f"spring.table_compression_m has {x.size} and spring.table_force_n {f.size} entries; "
                "both must have the same length, at least 2")
        if np.any(np.diff(x) <= 0):
            raise ParameterError(f"spring.table_compression_m = {list(self.compression_m)} is not allowed; "
                                 "it must be strictly increasing")

    def kernel_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(elongation ascending, tension) for :func:`kernel.spring_tension_n`."""
        e = -np.asarray(self.compression_m, dtype=float)[::-1].copy()
        t = -np.asarray(self.force_n_table, dtype=float)[::-1].copy()
        return e, t

    def force_n(self, compression_m: float) -> float:
        """Force pushing the ends apart at ``compression_m`` (the kernel's interpolation)."""
        e, t = self.kernel_table()
        return -kernel.spring_tension_n(-float(compression_m), 0.0, e, t)


def spring_from_params(d: Mapping[str, Any]) -> ConstantRateSpring | TableSpring:
    """``{rate_n_per_m: k}`` or ``{table_compression_m: [...], table_force_n: [...]}``."""
    if "table_compression_m" in d or "table_force_n" in d:
        return TableSpring(tuple(require(d, "table_compression_m", "spring")),
                           tuple(require(d, "table_force_n", "spring")))
    return ConstantRateSpring(float(check_finite("spring.rate_n_per_m", require(d, "rate_n_per_m", "spring"))))


#: ``end_stops.type``: the stiff linear stop of SPEC sec. 1, or a progressive damped elastomer.
END_STOP_TYPES = ("linear", "elastomer")
_ELASTOMER_KEYS = ("progressive_n_per_m3", "damping_n_s_per_m")


@dataclass(frozen=True)
class EndStops:
    """Bump and rebound stops beyond +stroke_ext_m (rebound) / -stroke_comp_m (jounce): the contact gaps.

    On the penetration d beyond a gap the stop pushes with k d + k3 d^3 + c v, never pulls
    (:func:`kernel.end_stop_tension_n`). ``linear`` (default): the stiff undamped spring of
    SPEC sec. 1 (k3 = c = 0). ``elastomer``: a progressive, damped rubber / PU bump stop, k
    its initial rate; its damping dissipates on loading only, the loop's hysteresis.
    Quarter car: at the wheel (z_def, v_def); FE corner: on the strut elongation and its rate.
    """

    enabled: bool
    stroke_ext_m: float
    stroke_comp_m: float
    rate_n_per_m: float
    kind: str = "linear"
    progressive_n_per_m3: float = 0.0
    damping_n_s_per_m: float = 0.0

    def __post_init__(self):
        for spec, stroke in zip(STOP_STROKES, (self.stroke_ext_m, self.stroke_comp_m)):
            spec.validate(stroke)
        STOP_RATE.validate(self.rate_n_per_m)
        check_choice("end_stops.type", self.kind, END_STOP_TYPES)
        for key, spec in zip(_ELASTOMER_KEYS, (STOP_PROGRESSIVE, STOP_DAMPING)):
            value = spec.validate(getattr(self, key))
            if self.kind == "linear" and value != 0.0:
                raise ParameterError(f"end_stops.{key} = {value!r} is not allowed with end_stops.type linear; "
                                     "it must be 0 (or use type: elastomer)")

    @classmethod
    def from_params(cls, d: Mapping[str, Any]) -> "EndStops":
        """From an ``end_stops`` mapping; ``stroke_m`` sets both strokes unless they are given apart."""
        stroke = d.get("stroke_m")
        return cls(bool(d.get("enabled", True)),
                   float(check_finite("end_stops.stroke_ext_m", d.get("stroke_ext_m", stroke))),
                   float(check_finite("end_stops.stroke_comp_m", d.get("stroke_comp_m", stroke))),
                   float(check_finite("end_stops.rate_n_per_m", require(d, "rate_n_per_m", "end_stops"))),
                   str(d.get("type", "linear")),
                   *(check_finite(f"end_stops.{key}", d.get(key, 0.0)) for key in _ELASTOMER_KEYS))

    def pack(self, p: np.ndarray) -> None:
        """Write the end-stop slots of the kernel parameter array ``p``."""
        p[kernel.P_END_STOPS] = 1.0 if self.enabled else 0.0
        p[kernel.P_STROKE_EXT] = self.stroke_ext_m
        p[kernel.P_STROKE_COMP] = self.stroke_comp_m
        p[kernel.P_END_STOP_RATE] = self.rate_n_per_m
        p[kernel.P_END_STOP_CUBIC] = self.progressive_n_per_m3
        p[kernel.P_END_STOP_DAMPING] = self.damping_n_s_per_m

    def force_n(self, z_def_m: float, v_def_mps: float = 0.0) -> float:
        """Vertical force of the stops on the body (positive up) at deflection z_def and its rate."""
        if not self.enabled:
            return 0.0
        p = np.zeros(kernel.N_PARAMS)
        self.pack(p)
        return -kernel.end_stop_tension_n(float(z_def_m), float(v_def_mps), p)

