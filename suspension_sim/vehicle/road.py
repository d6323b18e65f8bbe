"""Two-track roads: a left and a right profile; the rear wheels follow the front ones one wheelbase later.

Any road of suspension_sim.road can be a track (a bump under one wheel, under both, a
pothole as a negative step). The random two-track road is ISO 8608 on each track with the
coherence of an isotropic surface (Kamash & Robson 1978; Bogsjö 2007 for the n^-2 case):
the cross-spectrum of two parallel tracks a distance B apart is rho(n) Gd(n) with

    rho(n) = 2 pi n B K1(2 pi n B)          (K1: modified Bessel function of the second kind)

for the Gd ~ n^-2 line of ISO 8608 (rho -> 1 at long wavelengths, -> 0 at short ones).
Synthesis by phase shifts: the right track's cosine i has the left one's amplitude and its
phase shifted by +-arccos(rho_i) (the sign drawn from the seed), so each track has exactly
the class amplitudes, each component contributes exactly rho_i to the co-spectrum (its
cosine of the phase difference), and the quadrature part averages out over the components
(the isotropic cross-spectrum is real). docs/vehicle.md.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Any, Mapping

import numpy as np
from scipy.special import k1

from suspension_common.params import ParameterError, check_positive
from ..road.base import Road
from ..road.factory import make_road
from ..road.iso8608 import ISO8608Road


def isotropic_coherence(n_cpm: Any, track_m: float) -> np.ndarray:
    """rho(n) = 2 pi n B K1(2 pi n B): left-right coherency of an isotropic n^-2 road, tracks B apart.

    Examples
    --------
    1 at long wavelengths; at 2 pi n B = 1 it is K1(1) = 0.6019 (Abramowitz & Stegun table 9.8):

    >>> round(float(isotropic_coherence(1e-9, 1.5)), 6), round(float(isotropic_coherence(1 / (2 * np.pi), 1.0)), 4)
    (1.0, 0.6019)
    """
    u = 2.0 * np.pi * np.asarray(n_cpm, dtype=float) * check_positive("track_m", track_m, "m")
    return u * k1(u)


class _CoherentTrack(ISO8608Road):
    """The right track of an isotropic two-track ISO road: the left track's components, phases shifted."""

    def __init__(self, left: ISO8608Road, track_m: float):
        super().__init__(left.iso_class, left.seed, left.n_min, left.n_max, left.n_cpm.size, left.start,
                         left.fade_in, left.grid_step)
        self.coherence = isotropic_coherence(self.n_cpm, track_m)
        sign = np.where(np.random.default_rng([self.seed, 1]).random(self.n_cpm.size) < 0.5, -1.0, 1.0)
        self.phase_rad = left.phase_rad + sign * np.arccos(self.coherence)


class TwoTrackRoad:
    """Left and right road profiles; corner heights FL FR RL RR at a front-axle distance.

    The rear wheels run in the front wheels' tracks ``wheelbase_m`` behind them, so the
    rear height at x is the front one at x - wheelbase exactly.

    Examples
    --------
    A bump under the left wheels only, met by the rear wheel one wheelbase later:

    >>> from suspension_sim.road import HalfSineBump, FlatRoad
    >>> road = TwoTrackRoad(HalfSineBump(0.05, 1.0, start_m=10.0), FlatRoad(), wheelbase_m=2.8)
    >>> road.corner_heights_m(np.array([10.5, 13.3])).round(6).tolist()
    [[0.05, 0.0], [0.0, 0.0], [0.0, 0.05], [0.0, 0.0]]
    """

    def __init__(self, left: Road, right: Road, wheelbase_m: float):
        self.left = left
        self.right = right
        self.wheelbase_m = check_positive("wheelbase_m", wheelbase_m, "m")

    def corner_heights_m(self, x_m: np.ndarray) -> np.ndarray:
        """Road heights (4, *x.shape) under FL FR RL RR with the front axle at the distances ``x_m``."""
        x = np.asarray(x_m, dtype=float)
        behind = x - self.wheelbase_m
        return np.stack([self.left.height_m(x), self.right.height_m(x), self.left.height_m(behind),
                         self.right.height_m(behind)])


def coherent_two_track(left: ISO8608Road, track_m: float, wheelbase_m: float) -> TwoTrackRoad:
    """The ISO 8608 two-track road whose right track is coherent with ``left`` (module docstring)."""
    return TwoTrackRoad(left, _coherent_track(left, float(track_m)), wheelbase_m)


#: One right track per left road and track, as ``road.iso8608_road`` shares the left ones across runs.
_coherent_track = lru_cache(maxsize=64)(_CoherentTrack)


#: ``road.tracks`` of a vehicle road spec.
TRACK_LAYOUTS = ("both", "left", "right", "separate", "iso8608_coherent")


def make_two_track_road(spec: Mapping[str, Any], wheelbase_m: float, track_m: float, speed_mps: float | None = None,
                        seed: int = 0) -> TwoTrackRoad:
    """A two-track road from a spec: ``tracks`` and road specs as suspension_sim.road.make_road takes them.

    * ``both``: ``road`` under both tracks (a bump across the lane);
    * ``left`` / ``right``: ``road`` under that track only, the other flat (a single-wheel bump or pothole);
    * ``separate``: ``left_road`` and ``right_road``;
    * ``iso8608_coherent``: ``road`` is an ISO 8608 spec (its class, band, ...) for the left track;
      the right one is coherent with it (:func:`coherent_two_track`).

    ``separate`` ISO tracks get seeds ``seed`` and ``seed + 1`` (independent).
    """
    tracks = spec.get("tracks", "both")
    if tracks not in TRACK_LAYOUTS:
        raise ParameterError(f"road.tracks = {tracks!r} is not allowed; allowed: {', '.join(TRACK_LAYOUTS)}")
    flat = make_road({"type": "flat"})

    def road(key: str, seed_offset: int = 0) -> Road:
        if not isinstance(spec.get(key), Mapping):
            raise ParameterError(f"road.{key} = {spec.get(key)!r} is not allowed; a road spec mapping "
                                 f"(type: ...) is required with tracks: {tracks}")
        return make_road(spec[key], speed_mps, seed + seed_offset)

    if tracks == "both":
        one = road("road")
        return TwoTrackRoad(one, one, wheelbase_m)
    if tracks == "left":
        return TwoTrackRoad(road("road"), flat, wheelbase_m)
    if tracks == "right":
        return TwoTrackRoad(flat, road("road"), wheelbase_m)
    if tracks == "separate":
        return TwoTrackRoad(road("left_road"), road("right_road", 1), wheelbase_m)
    left = road("road")
    if not isinstance(left, ISO8608Road):
        raise ParameterError(f"road.road.type = {spec['road'].get('type')!r} is not allowed with tracks: "
                             "iso8608_coherent; allowed: iso8608")
    return coherent_two_track(left, track_m, wheelbase_m)
