"""Periodic inputs: harmonic base motion, sine sweep and stepped sine, all by distance.

A time frequency f at speed v is the spatial frequency n = f / v (cycles/m), so
Y sin(w t) with w = 2 pi v / L_r is Y sin(2 pi x / L_r) (SPEC sec. 4).
"""
from __future__ import annotations

import numpy as np

from suspension_common.params import check_choice, check_finite, check_int, check_positive
from .base import FlatRoad, Road, RoadSequence


class Harmonic(Road):
    """z_r = Y sin(2 pi (x - d) / L_r) for x >= d, flat before."""

    def __init__(self, amplitude_m: float, wavelength_m: float, start_m: float = 0.0):
        self.amplitude = check_finite("road.amplitude_m", amplitude_m)
        self.wavelength = check_positive("road.wavelength_m", wavelength_m, "m")
        self.start = check_finite("road.start_m", start_m)

    def height_m(self, x_m):
        """The sine's height at each distance, 0 before ``start_m``.

        Examples
        --------
        A quarter wavelength after the start the road is at its crest:

        >>> Harmonic(amplitude_m=0.01, wavelength_m=2.0).height_m([-1.0, 0.5]).tolist()
        [0.0, 0.01]
        """
        x = self._as_array(x_m) - self.start
        return np.where(x >= 0.0, self.amplitude * np.sin(2.0 * np.pi * x / self.wavelength), 0.0)


SWEEP_LAWS = ("linear", "log")


class SineSweep(Road):
    """Sine whose spatial frequency goes from n_start to n_end over length_m; flat outside.

    The frequency changes linearly or geometrically in distance (= in time at constant speed).
    """

    def __init__(self, amplitude_m: float, n_start_cpm: float, n_end_cpm: float, length_m: float,
                 start_m: float = 0.0, law: str = "linear"):
        self.amplitude = check_finite("road.amplitude_m", amplitude_m)
        self.n0 = check_positive("n_start_cpm", n_start_cpm, "cycles/m")
        self.n1 = check_positive("n_end_cpm", n_end_cpm, "cycles/m")
        self.length = check_positive("length_m", length_m, "m")
        self.start = check_finite("road.start_m", start_m)
        self.law = check_choice("road.sweep_law", law, SWEEP_LAWS)

    def phase_rad(self, xi: np.ndarray) -> np.ndarray:
        """Phase at local distance xi (its derivative / 2 pi is the local frequency)."""
        if self.law == "linear" or self.n1 == self.n0:
            return 2.0 * np.pi * (self.n0 * xi + 0.5 * (self.n1 - self.n0) * xi * xi / self.length)
        r = np.log(self.n1 / self.n0) / self.length
        return 2.0 * np.pi * self.n0 * np.expm1(r * xi) / r

    def height_m(self, x_m):
        """The sweep's height at each distance, 0 outside [start_m, start_m + length_m]."""
        xi = self._as_array(x_m) - self.start
        on = (xi >= 0.0) & (xi <= self.length)
        z = np.zeros_like(xi)
        z[on] = self.amplitude * np.sin(self.phase_rad(xi[on]))
        return z


class SteppedSine(RoadSequence):
    """Dwell of a whole number of cycles at each spatial frequency in turn.

    Each segment starts and ends at zero height, so the road is continuous.
    """

    def __init__(self, amplitude_m: float, wavenumbers_cpm, cycles_per_step: int = 10, start_m: float = 0.0):
        n = [check_positive(f"wavenumbers_cpm[{i}]", v, "cycles/m") for i, v in enumerate(wavenumbers_cpm)]
        cycles = check_int("road.cycles_per_step", cycles_per_step, 1)
        start = check_finite("road.start_m", start_m)
        segments = [(Harmonic(amplitude_m, 1.0 / ni), cycles / ni) for ni in n]
        if start > 0.0:
            segments.insert(0, (FlatRoad(), start))
        super().__init__(segments)
        self.wavenumbers_cpm = n
