"""Road interface and composition: every road is a vectorised function of distance."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from suspension_common.params import ParameterError

#: Longest distance a road parameter may span [m]: the farthest a scenario drives (its speed_mps
#: at most 100 m/s for its duration_s at most 1e5 s).
MAX_DISTANCE_M = 1e7


class Road:
    """Road height z_r [m] as a function of distance travelled x [m]."""

    def height_m(self, x_m: np.ndarray) -> np.ndarray:
        """Road height z_r [m] at each distance of ``x_m`` [m] (an array of the same shape)."""
        raise NotImplementedError

    @staticmethod
    def _as_array(x_m) -> np.ndarray:
        return np.asarray(x_m, dtype=float)


class FlatRoad(Road):
    """A flat road: z_r = 0 everywhere."""

    def height_m(self, x_m):
        """Zero at every distance."""
        return np.zeros_like(self._as_array(x_m))


class RoadSequence(Road):
    """Segments one after another, each seeing its own local distance.

    Segment i covers [s_i, s_i + length_i) and sees the local distance x - s_i. Beyond
    the last segment the road is flat (0), unless the last length is infinite.
    """

    def __init__(self, segments: Sequence[tuple[Road, float]]):
        if not segments:
            raise ParameterError("road.segments = [] is not allowed; give at least one segment")
        self.roads = [r for r, _ in segments]
        lengths = [float(length) for _, length in segments]
        for i, length in enumerate(lengths):
            if not (length > 0.0) or (np.isinf(length) and i < len(lengths) - 1):
                raise ParameterError(f"road.segments[{i}].segment_length_m = {length!r} is not allowed; it must be "
                                     "> 0 and finite (only the last segment may be inf)")
        self.starts_m = np.concatenate(([0.0], np.cumsum(lengths)[:-1]))
        self.ends_m = self.starts_m + np.asarray(lengths)

    def height_m(self, x_m):
        """Height of the segment each distance falls in, at its local distance."""
        x = self._as_array(x_m)
        z = np.zeros_like(x)
        for road, start, end in zip(self.roads, self.starts_m, self.ends_m):
            inside = (x >= start) & (x < end)
            if np.any(inside):
                z[inside] = road.height_m(x[inside] - start)
        return z
