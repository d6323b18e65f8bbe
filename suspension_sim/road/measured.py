"""Measured road profile from a CSV file of (distance [m], height [m]) rows."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from suspension_common.params import ParameterError, check_finite, read_numeric_csv
from .base import Road

#: Largest |height| accepted from a measured profile [m]. A profile is the road relative
#: to its reference line, band-limited like ISO 8608 data (wavelengths up to ~100 m):
#: potholes, kerbs and bumps stay within decimetres, and a quarter car with ~0.1 m of
#: stroke cannot drive more than this anyway. Larger values are almost always a unit
#: error (mm written as m) or an undetrended grade, which a quarter car (no pitch, gravity
#: cancelled at equilibrium) would turn into a fictitious vertical ride.
MAX_HEIGHT_M = 0.5
CSV_FORM = (f"a CSV of distance_m,height_m rows is required (comma-separated numbers in metres, distance strictly "
            f"increasing, |height| <= {MAX_HEIGHT_M} m, one header line and '#' comments allowed)")


class MeasuredProfile(Road):
    """Linear interpolation of the measured points; the end heights hold outside them.

    A header line is allowed; distances must be strictly increasing.
    """

    def __init__(self, csv_path: str | Path, start_m: float = 0.0):
        path = Path(csv_path)
        if not path.is_file():
            raise ParameterError(f"road.csv_path = {str(csv_path)!r} does not exist; {CSV_FORM}")
        _, rows = read_numeric_csv(path, CSV_FORM, min_columns=2)
        if len(rows) < 2:
            raise ParameterError(f"road.csv_path = {str(path)!r} has {len(rows)} data row(s); at least 2 rows of "
                                 "distance_m,height_m are required")
        data = np.array(rows, dtype=float)
        self.distance_m, self.profile_m = data[:, 0].copy(), data[:, 1].copy()
        if not np.all(np.isfinite(data[:, :2])):
            raise ParameterError(f"road.csv_path = {str(path)!r} contains NaN/inf; finite values are required")
        steps = np.diff(self.distance_m)
        if np.any(steps <= 0):
            bad = int(np.argmax(steps <= 0)) + 1
            raise ParameterError(
                f"road.csv_path = {str(path)!r}: distance is not strictly increasing at row {bad} "
                f"({float(self.distance_m[bad - 1])!r} then {float(self.distance_m[bad])!r}); "
                "strictly increasing distance is required")
        high = np.abs(self.profile_m) > MAX_HEIGHT_M
        if np.any(high):
            row = int(np.argmax(high))
            raise ParameterError(
                f"road.csv_path = {str(path)!r}: height {float(self.profile_m[row])!r} m "
                f"at distance {float(self.distance_m[row])!r} m "
                f"(data row {row + 1}) is beyond the physical bound of a road profile: |height| <= {MAX_HEIGHT_M} m "
                "is allowed, in metres relative to the road's reference line (mm given as m? grade not removed?)")
        self.start = check_finite("road.start_m", start_m)

    def height_m(self, x_m):
        """The profile interpolated at each distance from ``start_m``."""
        return np.interp(self._as_array(x_m) - self.start, self.distance_m, self.profile_m)
