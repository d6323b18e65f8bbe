"""Fatigue: rainflow counting, Basquin S-N curve, Goodman mean-stress correction, Miner's rule."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from suspension_common.params import (ParameterError, check_choice, check_positive, check_range, config_path,
                                      load_params_file, require)
from .materials import Material

MEAN_STRESS = ("goodman", "none")
BELOW_ENDURANCE = ("basquin", "cutoff")


@dataclass(frozen=True)
class SNCurve:
    """Basquin S_a = A N^b (b < 0), amplitude S_a in Pa for fully reversed loading.

    Examples
    --------
    Through 0.9 Su at 1e3 cycles and Se = 0.5 Su at 1e6 cycles (Su = 500 MPa); Goodman
    turns 100 MPa about a 250 MPa mean into 100 / (1 - 250/500) = 200 MPa fully reversed:

    >>> from suspension_sim.stress.materials import Material
    >>> steel = Material("steel", 350e6, 500e6, 210e9, 0.3, 7850.0, endurance_ratio=0.5)
    >>> curve = SNCurve.from_ultimate(steel)
    >>> [round(float(n)) for n in curve.cycles_to_failure([450e6, 250e6])]
    [1000, 1000000]
    >>> print(curve.equivalent_amplitude(100e6, 250e6) / 1e6)
    200.0
    """

    A_pa: float
    b: float
    endurance_pa: float
    endurance_cycles: float
    ultimate_pa: float
    mean_stress: str = "goodman"
    below_endurance: str = "basquin"

    @classmethod
    def from_ultimate(cls, material: Material, f_1e3: float = 0.9, endurance_cycles: float = 1e6,
                      marin_factor: float = 1.0, mean_stress: str = "goodman",
                      below_endurance: str = "basquin") -> "SNCurve":
        """Line through (1e3, f_1e3 Su) and (endurance_cycles, Se), Se = marin x ratio x Su."""
        su = material.ultimate_pa
        s3 = check_range("f_1e3", f_1e3, 0.1, 1.0) * su
        se = check_range("marin_factor", marin_factor, 0.05, 1.0) * material.endurance_ratio * su
        ne = check_positive("endurance_cycles", endurance_cycles)
        if ne <= 1e3 or se >= s3:
            raise ParameterError(f"endurance_cycles = {ne} and Se = {se} Pa give no falling S-N line; "
                                 f"endurance_cycles > 1e3 and Se < f_1e3 Su = {s3} Pa are required")
        b = math.log10(se / s3) / math.log10(ne / 1e3)
        return cls(s3 / 1e3 ** b, b, se, ne, su, check_choice("mean_stress", mean_stress, MEAN_STRESS),
                   check_choice("below_endurance", below_endurance, BELOW_ENDURANCE))

    def cycles_to_failure(self, amplitude_pa, mean_pa=0.0) -> np.ndarray:
        """N for cycles of amplitude and mean (Goodman-equivalent amplitude if enabled)."""
        sa = self.equivalent_amplitude(amplitude_pa, mean_pa)
        with np.errstate(divide="ignore", over="ignore"):
            n = np.where(sa > 0.0, (sa / self.A_pa) ** (1.0 / self.b), np.inf)
        if self.below_endurance == "cutoff":
            n = np.where(sa < self.endurance_pa, np.inf, n)
        return n

    def equivalent_amplitude(self, amplitude_pa, mean_pa=0.0) -> np.ndarray:
        """Fully reversed amplitude [Pa] of cycles with a mean (Goodman for tensile means, if enabled)."""
        sa = np.abs(np.asarray(amplitude_pa, dtype=float))
        sm = np.broadcast_to(np.asarray(mean_pa, dtype=float), sa.shape)
        if self.mean_stress == "none":
            return sa
        # Goodman for tensile means; compressive means are conservatively not credited.
        ratio = np.clip(sm, 0.0, None) / self.ultimate_pa
        with np.errstate(divide="ignore"):
            return np.where(ratio < 1.0, sa / np.maximum(1.0 - ratio, 1e-300), np.inf)


def sn_curve_for(material: Material, path: str | Path | None = None) -> SNCurve:
    """S-N curve of ``material`` with the rules of config/fatigue.yaml (or ``path``)."""
    p = require(load_params_file(path or config_path("fatigue.yaml")), "fatigue", "fatigue.yaml")
    return SNCurve.from_ultimate(material, p.get("f_1e3", 0.9), p.get("endurance_cycles", 1e6),
                                 p.get("marin_factor", 1.0), p.get("mean_stress", "goodman"),
                                 p.get("below_endurance", "basquin"))


def rainflow_cycles(series) -> np.ndarray:
    """ASTM E1049 rainflow cycles of a stress history as rows (range, mean, count)."""
    x = np.asarray(series, dtype=float)
    if x.ndim != 1:
        raise ParameterError(f"stress series has shape {x.shape}; a 1-D series is required")
    return _rainflow(np.ascontiguousarray(x))


@njit(cache=True)
def _rainflow(x):
    """The cycles of the ``rainflow`` package's ``extract_cycles`` (3.2.0), in its order and arithmetic, compiled.

    A study summarises four points of every run; the package's Python loop was a third of a run's cost.
    Written here because no compiled library counts the same cycles (fatpack keeps a residue instead
    of the ASTM half cycles, rfcnt counts into classes); the package is the test's reference.
    Reversals: the first and last samples and each sample where the slope changes sign (plateaus skipped).
    """
    n = x.size
    rev = np.empty(n)
    m = 0
    if n >= 2:
        x_cur = x[1]
        d_last = x_cur - x[0]
        rev[0] = x[0]
        m = 1
        for i in range(2, n):
            if x[i] == x_cur:
                continue
            d_next = x[i] - x_cur
            if d_last * d_next < 0:
                rev[m] = x_cur
                m += 1
            x_cur = x[i]
            d_last = d_next
        if n > 2:
            rev[m] = x[n - 1]
            m += 1
    out = np.empty((m, 3))
    c = 0
    stack = np.empty(m)
    lo = hi = 0                 # stack[lo:hi] holds the points not yet counted
    for r in range(m):
        stack[hi] = rev[r]
        hi += 1
        while hi - lo >= 3:
            x1, x2, x3 = stack[hi - 3], stack[hi - 2], stack[hi - 1]
            if abs(x3 - x2) < abs(x2 - x1):
                break
            if hi - lo == 3:    # the range holds the starting point: a half cycle
                out[c, 0], out[c, 1], out[c, 2] = abs(stack[lo] - stack[lo + 1]), 0.5 * (stack[lo] + stack[lo + 1]), 0.5
                lo += 1
            else:               # a full cycle: its peak and valley leave the stack
                out[c, 0], out[c, 1], out[c, 2] = abs(x1 - x2), 0.5 * (x1 + x2), 1.0
                stack[hi - 3] = x3
                hi -= 2
            c += 1
    while hi - lo > 1:          # the residue: half cycles
        out[c, 0], out[c, 1], out[c, 2] = abs(stack[lo] - stack[lo + 1]), 0.5 * (stack[lo] + stack[lo + 1]), 0.5
        lo += 1
        c += 1
    return out[:c]


def miner_damage(cycles: np.ndarray, curve: SNCurve) -> float:
    """Palmgren-Miner damage sum n_i / N_i of (range, mean, count) rows."""
    cycles = np.asarray(cycles, dtype=float).reshape(-1, 3)
    if not len(cycles):
        return 0.0
    n_fail = curve.cycles_to_failure(cycles[:, 0] / 2.0, cycles[:, 1])
    with np.errstate(divide="ignore"):  # a mean at or above Su fails at once: damage inf
        return float(np.sum(cycles[:, 2] / n_fail))
