"""Beam cross-sections: area, second moment, extreme fibre, shear factors.

A section turns the few dimensions an engineer reads off a drawing into the properties
the frame element and the stress recovery need, so no element or component carries
hand-computed section constants.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from suspension_common.params import ParameterError, check_positive, check_choice, require

SECTION_TYPES = ("rectangle", "rect_tube", "circle", "tube", "generic")


@dataclass(frozen=True)
class Section:
    """Plane-frame section properties (bending about the out-of-plane axis).

    ``kappa`` is the Timoshenko shear correction factor (shear area = kappa A);
    ``shear_stress_factor`` gives the peak transverse shear stress tau_max = factor V / A.
    """

    area_m2: float
    inertia_m4: float
    fibre_m: float
    kappa: float
    shear_stress_factor: float
    kind: str = "generic"


def _thin_wall(name: str, t: float, limit: float, what: str) -> None:
    if 2.0 * t >= limit:
        raise ParameterError(f"{name}.t_m = {t} is not allowed; it must be < {what}/2 = {limit / 2.0}")


def section_from_params(p: Mapping[str, Any], name: str = "section") -> Section:
    """Build a :class:`Section` from a YAML mapping (``type`` plus dimensions in metres).

    Any computed property may be overridden by giving it explicitly (``kappa``,
    ``shear_stress_factor``), e.g. the SPEC's kappa = 0.8333 for its validation beam.

    Examples
    --------
    A 0.2 m x 0.4 m rectangle: A = b h = 0.08 m^2, I = b h^3 / 12 = 1.0667e-3 m^4, kappa = 5/6:

    >>> s = section_from_params({"type": "rectangle", "b_m": 0.2, "h_m": 0.4})
    >>> print(f"{s.area_m2:.6g} {s.inertia_m4:.6g} {s.fibre_m:.6g} {s.kappa:.6g}")
    0.08 0.00106667 0.2 0.833333
    """
    kind = check_choice(f"{name}.type", p.get("type", "generic"), SECTION_TYPES)
    if kind == "rectangle":
        b = check_positive(f"{name}.b_m", require(p, "b_m", name), "m")
        h = check_positive(f"{name}.h_m", require(p, "h_m", name), "m")
        a, i, c = b * h, b * h ** 3 / 12.0, h / 2.0
        kappa, tau = 5.0 / 6.0, 1.5
    elif kind == "rect_tube":
        b = check_positive(f"{name}.b_m", require(p, "b_m", name), "m")
        h = check_positive(f"{name}.h_m", require(p, "h_m", name), "m")
        t = check_positive(f"{name}.t_m", require(p, "t_m", name), "m")
        _thin_wall(name, t, min(b, h), "min(b_m, h_m)")
        bi, hi = b - 2 * t, h - 2 * t
        a = b * h - bi * hi
        i = (b * h ** 3 - bi * hi ** 3) / 12.0
        c = h / 2.0
        # Webs carry the shear: kappa ~ web area / total area; tau_max = V Q / (I * 2t).
        kappa = 2.0 * h * t / a
        q = b * h ** 2 / 8.0 - bi * hi ** 2 / 8.0
        tau = q * a / (i * 2.0 * t)
    elif kind == "circle":
        d = check_positive(f"{name}.d_m", require(p, "d_m", name), "m")
        a, i, c = math.pi * d ** 2 / 4.0, math.pi * d ** 4 / 64.0, d / 2.0
        kappa, tau = 0.9, 4.0 / 3.0
    elif kind == "tube":
        d = check_positive(f"{name}.d_m", require(p, "d_m", name), "m")
        t = check_positive(f"{name}.t_m", require(p, "t_m", name), "m")
        _thin_wall(name, t, d, "d_m")
        di = d - 2 * t
        a = math.pi * (d ** 2 - di ** 2) / 4.0
        i = math.pi * (d ** 4 - di ** 4) / 64.0
        c = d / 2.0
        # Exact Q of an annulus about its centroid: (d^3 - di^3) / 12.
        kappa = 0.5
        tau = (d ** 3 - di ** 3) / 12.0 * a / (i * 2.0 * t)
    else:
        a = check_positive(f"{name}.area_m2", require(p, "area_m2", name), "m^2")
        i = check_positive(f"{name}.inertia_m4", require(p, "inertia_m4", name), "m^4")
        c = check_positive(f"{name}.fibre_m", require(p, "fibre_m", name), "m")
        kappa, tau = 5.0 / 6.0, 1.5
    kappa = check_positive(f"{name}.kappa", p.get("kappa", kappa))
    tau = check_positive(f"{name}.shear_stress_factor", p.get("shear_stress_factor", tau))
    return Section(a, i, c, kappa, tau, kind)
