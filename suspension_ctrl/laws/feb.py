"""FEB, frequency-estimation based (Lozoya-Santos et al.): soft if the body's frequency lies in a soft band.

Hard otherwise, and hard while no estimate exists. The dominant frequency of the body
motion comes from :mod:`suspension_ctrl.frequency_estimator`. Bands are given as a flat
list of edges ``[lo1, hi1, lo2, hi2, ...]`` in Hz (ROS parameters cannot nest lists); a
band is ``lo <= f < hi``; ``.inf`` is allowed as the last edge.
``switching_function`` is +1 outside the soft bands (hard) and -1 inside (soft).
"""
from __future__ import annotations

import math

from suspension_common.params import ParameterError, ParamSpec

from ..frequency_estimator import SPECS as ESTIMATOR_SPECS, ZeroCrossingFrequencyEstimator
from ..estimator_pool import StateBlock
from .base import CURRENT_SPECS, Law

BANDS = "feb.soft_bands_hz"


def parse_bands(value) -> tuple[tuple[float, float], ...]:
    """Flat edge list -> ((lo, hi), ...): an even count of ascending edges, lo >= 0.

    Examples
    --------
    >>> parse_bands([1.85, 7.63, 12.58, float("inf")])
    ((1.85, 7.63), (12.58, inf))

    Overlapping bands are refused:

    >>> parse_bands([1.0, 8.0, 5.0, 12.0])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    suspension_common.errors.ParameterError: feb.soft_bands_hz = [1.0, 8.0, 5.0, 12.0] is not allowed; edges must ...
    """
    try:
        edges = [float(x) for x in value]
    except (TypeError, ValueError):
        raise ParameterError(f"{BANDS} = {value!r} is not a list of numbers [lo1, hi1, lo2, hi2, ...] in Hz") from None
    if not edges or len(edges) % 2:
        raise ParameterError(f"{BANDS} = {edges} must hold an even, non-zero number of edges [lo1, hi1, ...] in Hz")
    if any(math.isnan(e) for e in edges) or edges[0] < 0.0 or any(b <= a for a, b in zip(edges, edges[1:])):
        raise ParameterError(f"{BANDS} = {edges} is not allowed; edges must be >= 0 and strictly ascending "
                             "(bands in order, not overlapping)")
    if math.isinf(edges[-2]):
        raise ParameterError(f"{BANDS} = {edges} is not allowed; only the last edge may be .inf")
    return tuple(zip(edges[0::2], edges[1::2]))


class FebLaw(Law):
    """Reads a_s_mps2 only."""

    name = "feb"
    specs = CURRENT_SPECS + (
        ParamSpec(BANDS, [1.85, 7.63, 12.58, math.inf],  # scripts/derive_feb_bands.py, sedan_mr
                  "soft frequency bands as flat edges [lo1, hi1, lo2, hi2, ...]; soft if lo <= f < hi", unit="Hz"),
    ) + ESTIMATOR_SPECS
    uses = ("a_s_mps2",)

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        # validated ascending edges, flat: [lo1, hi1, lo2, hi2, ...], as the kernel's block [n, edges...]
        edges = [edge for band in parse_bands(values[BANDS]) for edge in band]
        self._edges = StateBlock([len(edges)] + edges)
        config = tuple(values[s.name] for s in ESTIMATOR_SPECS)
        self._estimator = pool.get(("frequency", dt_s) + config,
                                   lambda: ZeroCrossingFrequencyEstimator(dt_s, *config))

    def slots(self, place) -> list[float]:
        """The estimator's (po, so), the edges' po."""
        return [*place(self._estimator), place(self._edges)[0]]
