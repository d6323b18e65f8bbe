"""ISO 8608 random road, classes A-H, synthesised as a seeded sum of cosines.

    z(x) = sum_i sqrt(2 Gd(n_i) dn) cos(2 pi n_i x + phi_i),  Gd(n) = Gd(n0) (n / n0)^-2

with n_i the midpoints of n_components equal bands over [n_min, n_max] and phi_i
uniform in [0, 2 pi) from the seed. The sum is evaluated on a fixed distance grid (nodes
j * grid_step_m) and interpolated linearly in between: the vehicle samples the road far
more densely than its shortest wavelength (1/n_max). Nodes come in fixed chunks, cached,
so a value never depends on which distances were asked for together. Within a chunk
starting at x_c, cos(2 pi n_i (x_c + j dx) + phi_i) is expanded with the angle-sum
formula, so the cosines of 2 pi n_i j dx are tabled once and a chunk costs multiply-adds
instead of chunk x components cosines (in a compiled loop: a fixed summation order,
single-threaded, unlike BLAS).
"""
from __future__ import annotations

import threading
from functools import lru_cache

import numpy as np
from numba import njit

from suspension_common.params import ParameterError, ParamSpec, check_choice, check_finite, check_int, check_range
from .base import MAX_DISTANCE_M, Road

REFERENCE_SPATIAL_FREQUENCY_CPM = 0.1
#: Default synthesis band [cycles/m] (SPEC sec. 4: about 0.011-2.83 cycles/m).
SYNTHESIS_BAND_CPM = (0.011, 2.83)
#: Geometric-mean Gd(n0) per class [m^3] (SPEC sec. 4; the class limits are twice these).
CLASS_GD_N0_M3 = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}

#: Highest spatial frequency a synthesis may reach [cycles/m]: wavelengths under 1 cm are texture,
#: which a tire's 0.1-0.2 m contact patch averages out (ISO 8608 classifies 0.011-2.83 cycles/m).
MAX_SPATIAL_FREQUENCY_CPM = 100.0
#: The synthesis parameters' ranges (``road.`` + name in scenarios); the factory declares these very specs.
N_MIN = ParamSpec("n_min_cpm", SYNTHESIS_BAND_CPM[0], "lowest synthesised spatial frequency (below n_max_cpm)",
                  min=1e-4, max=MAX_SPATIAL_FREQUENCY_CPM, unit="cycles/m")
N_MAX = ParamSpec("n_max_cpm", SYNTHESIS_BAND_CPM[1], "highest synthesised spatial frequency; at most "
                  f"{MAX_SPATIAL_FREQUENCY_CPM:g} cycles/m: shorter wavelengths are texture the tire's contact patch "
                  "averages out", min=1e-3, max=MAX_SPATIAL_FREQUENCY_CPM, unit="cycles/m")
GRID_STEP = ParamSpec("grid_step_m", 0.01, "ISO road evaluation grid (linear interpolation between); at most half "
                      "the shortest synthesised wavelength, 1 / (2 n_max_cpm), or the grid aliases it", min=1e-4,
                      max=0.5 / N_MAX.min, unit="m")
FADE_IN = ParamSpec("fade_in_m", 5.0, "cosine fade-in of the ISO road (avoids a start step)", min=0.0,
                    max=MAX_DISTANCE_M, unit="m")

_CHUNK_NODES = 512
_CACHE_CHUNKS = 256


@njit(cache=True)
def _chunk_nodes(cos_offset, sin_offset, a_cos, a_sin):
    """The sum over i of a_cos_i cos(offset_ij) - a_sin_i sin(offset_ij) for every node j.

    Summed over i in ascending order. The nodes are the inner loop: independent sums, so
    it vectorises and each node still adds its terms in the same order.
    """
    out = np.zeros(cos_offset.shape[1])
    for i in range(cos_offset.shape[0]):
        for j in range(cos_offset.shape[1]):
            out[j] += cos_offset[i, j] * a_cos[i] - sin_offset[i, j] * a_sin[i]
    return out


@lru_cache(maxsize=8)
def _offset_tables(n_min: float, n_max: float, n: int, grid_step: float) -> tuple[np.ndarray, np.ndarray]:
    """The cosines and sines of 2 pi n_i j dx [component, node], read-only: one table per band and grid.

    Tabled once per process (8 MB for the default 1000 components), not once per road.
    """
    dn = (n_max - n_min) / n
    offset = 2.0 * np.pi * np.outer(n_min + (np.arange(n) + 0.5) * dn, np.arange(_CHUNK_NODES + 1) * grid_step)
    tables = np.cos(offset), np.sin(offset)
    for table in tables:
        table.flags.writeable = False
    return tables


class ISO8608Road(Road):
    """ISO 8608 class road (see the module docstring), seeded, from ``start_m`` on.

    Examples
    --------
    The class lines Gd(n0) at n0 = 0.1 cycles/m, ISO 8608 geometric means in 1e-6 m^3:

    >>> {c: round(gd * 1e6) for c, gd in CLASS_GD_N0_M3.items()}
    {'A': 16, 'B': 64, 'C': 256, 'D': 1024, 'E': 4096, 'F': 16384, 'G': 65536, 'H': 262144}

    Gd falls with n^-2: a class C road at twice n0 has a quarter of Gd(n0):

    >>> print(ISO8608Road("C", seed=1).gd_m3(0.2) / CLASS_GD_N0_M3["C"])
    0.25
    """

    def __init__(self, iso_class: str, seed: int, n_min_cpm: float = SYNTHESIS_BAND_CPM[0],
                 n_max_cpm: float = SYNTHESIS_BAND_CPM[1],
                 n_components: int = 1000, start_m: float = 0.0, fade_in_m: float = 0.0,
                 grid_step_m: float = 0.01):
        self.iso_class = check_choice("road.iso_class", iso_class, CLASS_GD_N0_M3)
        self.seed = check_int("seed", seed, 0)
        self.n_min, self.n_max, self.fade_in, self.grid_step = (
            check_range(f"road.{spec.name}", value, spec.min, spec.max, spec.unit)
            for spec, value in ((N_MIN, n_min_cpm), (N_MAX, n_max_cpm), (FADE_IN, fade_in_m), (GRID_STEP, grid_step_m)))
        if self.n_max <= self.n_min:
            raise ParameterError(f"road.n_max_cpm = {n_max_cpm!r} is not allowed; "
                                 f"it must be > road.n_min_cpm = {n_min_cpm!r}")
        if self.grid_step > 0.5 / self.n_max:
            raise ParameterError(f"road.grid_step_m = {grid_step_m!r} m is not allowed with road.n_max_cpm = "
                                 f"{n_max_cpm!r}; it must be <= 1 / (2 n_max_cpm) = {0.5 / self.n_max:.6g} m, "
                                 "or the grid aliases the shortest synthesised wavelength")
        self.start = check_finite("road.start_m", start_m)
        n = check_int("road.n_components", n_components, 1)
        dn = (self.n_max - self.n_min) / n
        self.n_cpm = self.n_min + (np.arange(n) + 0.5) * dn
        self.amplitude_m = np.sqrt(2.0 * self.gd_m3(self.n_cpm) * dn)
        self.phase_rad = np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, n)
        self._chunks: dict[int, np.ndarray] = {}
        self._lock = threading.Lock()     # batch runs may share one road across threads
        self._cos_offset, self._sin_offset = _offset_tables(self.n_min, self.n_max, n, self.grid_step)

    @property
    def gd_n0_m3(self) -> float:
        """Gd(n0) [m^3] of this road's class."""
        return CLASS_GD_N0_M3[self.iso_class]

    def gd_m3(self, n_cpm) -> np.ndarray:
        """Class line Gd(n) [m^3] (displacement PSD, one-sided, per cycles/m)."""
        return self.gd_n0_m3 * (np.asarray(n_cpm, dtype=float) / REFERENCE_SPATIAL_FREQUENCY_CPM) ** -2

    def rms_m(self) -> float:
        """RMS height of the synthesised band: sqrt(integral of Gd over [n_min, n_max])."""
        n0 = REFERENCE_SPATIAL_FREQUENCY_CPM
        return float(np.sqrt(self.gd_n0_m3 * n0 * n0 * (1.0 / self.n_min - 1.0 / self.n_max)))

    def _chunk(self, c: int) -> np.ndarray:
        with self._lock:
            nodes = self._chunks.get(c)
            if nodes is None:
                alpha = 2.0 * np.pi * self.n_cpm * (c * _CHUNK_NODES * self.grid_step) + self.phase_rad
                nodes = _chunk_nodes(self._cos_offset, self._sin_offset, self.amplitude_m * np.cos(alpha),
                                     self.amplitude_m * np.sin(alpha))
                if len(self._chunks) >= _CACHE_CHUNKS:
                    self._chunks.pop(next(iter(self._chunks)))
                self._chunks[c] = nodes
            return nodes

    def height_m(self, x_m):
        """The synthesised profile at each distance (0 before ``start_m``, faded in over ``fade_in_m``)."""
        x = self._as_array(x_m)
        xi = x - self.start
        z = np.zeros_like(x)
        on = xi >= 0.0
        if not np.any(on):
            return z
        xl = xi[on]
        j = xl / self.grid_step
        c_lo, c_hi = int(np.floor(j.min())) // _CHUNK_NODES, int(np.floor(j.max())) // _CHUNK_NODES
        nodes = np.concatenate([self._chunk(c)[:-1] for c in range(c_lo, c_hi + 1)]
                               + [self._chunk(c_hi)[-1:]])
        base = c_lo * _CHUNK_NODES
        grid = (base + np.arange(nodes.size)) * self.grid_step
        zl = np.interp(xl, grid, nodes)
        if self.fade_in > 0.0:
            w = np.clip(xl / self.fade_in, 0.0, 1.0)
            zl = zl * (0.5 - 0.5 * np.cos(np.pi * w))
        z[on] = zl
        return z


#: The :class:`ISO8608Road` of these arguments, one per process (the recently used 64). A study
#: runs each road under many settings and vehicles: they share one road and so its synthesised
#: chunks (a road is never changed once made; its chunk cache is locked), not synthesise it
#: again per run.
iso8608_road = lru_cache(maxsize=64)(ISO8608Road)
