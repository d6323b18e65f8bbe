"""Discrete obstacles: half-sine, step and sinusoidal (1 - cos) bumps, one or a row.

Bump i of a row starts at start_m + i (length_m + gap_m). ``standard_bump`` gives the
chord and height of the standard circular bumps of config/roads/standard_bumps.yaml.
"""
from __future__ import annotations

import math

import numpy as np

from suspension_common.params import (check_choice, check_finite, check_int, check_nonnegative, check_positive,
                                      config_path, load_params_file)
from .base import Road


class _Bump(Road):
    def __init__(self, height_m: float, length_m: float, start_m: float = 0.0, count: int = 1,
                 gap_m: float = 0.0):
        self.height = check_finite("road.height_m", height_m)
        self.length = check_positive("road.length_m", length_m, "m")
        self.start = check_finite("road.start_m", start_m)
        self.count = check_int("road.count", count, 1)
        self.gap = check_nonnegative("road.gap_m", gap_m, "m")

    def _shape(self, xi: np.ndarray) -> np.ndarray:
        """Profile over one bump, xi in [0, 1), peak 1."""
        raise NotImplementedError

    def height_m(self, x_m):
        x = self._as_array(x_m) - self.start
        pitch = self.length + self.gap
        i = np.floor(x / pitch)
        local = x - i * pitch
        on = (i >= 0) & (i < self.count) & (local < self.length)
        z = np.zeros_like(x)
        z[on] = self.height * self._shape(local[on] / self.length)
        return z


class HalfSineBump(_Bump):
    """z_r = h sin(pi (x - d) / L) over the chord (SPEC sec. 4)."""

    def _shape(self, xi):
        return np.sin(np.pi * xi)


class StepBump(_Bump):
    """A plateau of height h and length L with vertical edges."""

    def _shape(self, xi):
        return np.ones_like(xi)


class SineBump(_Bump):
    """One full cosine period, z_r = h (1 - cos(2 pi (x - d) / L)) / 2: smooth edges."""

    def _shape(self, xi):
        return 0.5 * (1.0 - np.cos(2.0 * np.pi * xi))


def standard_bumps() -> dict[str, dict]:
    """Named standard bumps: {name: {chord_m, height_m, ...}} from the YAML table.

    Circular bumps are given by radius and chord; their height is the sagitta
    R - sqrt(R^2 - (c/2)^2), and they are modelled as half-sines of that chord.
    """
    table = load_params_file(config_path("roads", "standard_bumps.yaml"))["bumps"]
    out = {}
    for name, b in table.items():
        b = dict(b)
        if "radius_m" in b:
            r, c = b["radius_m"], b["chord_m"]
            b["height_m"] = r - math.sqrt(r * r - 0.25 * c * c)
        out[name] = b
    return out


def standard_bump(name: str, start_m: float = 0.0, count: int = 1, gap_m: float = 0.0) -> HalfSineBump:
    """The named bump of :func:`standard_bumps` as a half-sine, ``count`` times ``gap_m`` apart from ``start_m``."""
    table = standard_bumps()
    b = table[check_choice("road.standard_bump", name, table)]
    return HalfSineBump(b["height_m"], b["chord_m"], start_m, count, gap_m)
