"""Measured road profile from a CSV file of (distance [m], height [m]) rows."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..params import ParameterError, check_finite
from .base import Road


class MeasuredProfile(Road):
    """Linear interpolation of the measured points; the end heights hold outside them.
    A header line is allowed; distances must be strictly increasing."""

    def __init__(self, csv_path: str | Path, start_m: float = 0.0):
        path = Path(csv_path)
        if not path.is_file():
            raise ParameterError(f"road.csv_path = {str(csv_path)!r} does not exist; a CSV file of "
                                 "distance_m,height_m rows is required")
        try:
            data = np.loadtxt(path, delimiter=",", ndmin=2, comments="#")
        except ValueError:
            data = np.loadtxt(path, delimiter=",", ndmin=2, comments="#", skiprows=1)
        if data.shape[1] < 2 or data.shape[0] < 2:
            raise ParameterError(f"road.csv_path = {str(path)!r} has shape {data.shape}; at least 2 rows of "
                                 "distance_m,height_m are required")
        self.distance_m, self.profile_m = data[:, 0].copy(), data[:, 1].copy()
        if not np.all(np.isfinite(data[:, :2])):
            raise ParameterError(f"road.csv_path = {str(path)!r} contains NaN/inf; finite values are required")
        steps = np.diff(self.distance_m)
        if np.any(steps <= 0):
            bad = int(np.argmax(steps <= 0)) + 1
            raise ParameterError(
                f"road.csv_path = {str(path)!r}: distance is not strictly increasing at row {bad} "
                f"({self.distance_m[bad - 1]!r} then {self.distance_m[bad]!r}); strictly increasing distance is required")
        self.start = check_finite("road.start_m", start_m)

    def height_m(self, x_m):
        return np.interp(self._as_array(x_m) - self.start, self.distance_m, self.profile_m)
