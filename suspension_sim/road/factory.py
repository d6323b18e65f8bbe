"""Build any road from a flat spec dict (the ``road.*`` scenario parameters).

Time-based inputs (harmonic by frequency, sweep, stepped sine) are converted to distance
with the vehicle speed: n = f / v cycles/m, sweep length = v * sweep_duration_s.
"""
from __future__ import annotations

from typing import Any, Mapping

from suspension_common.params import ParameterError, ParamSpec, check_choice, check_positive, validate_all
from .base import MAX_DISTANCE_M, FlatRoad, Road, RoadSequence
from .bumps import HalfSineBump, SineBump, StepBump, standard_bump
from .harmonic import SWEEP_LAWS, Harmonic, SineSweep, SteppedSine
from .iso8608 import CLASS_GD_N0_M3, FADE_IN, GRID_STEP, N_MAX, N_MIN, iso8608_road
from .measured import MeasuredProfile

ROAD_TYPES = ("flat", "half_sine", "standard_bump", "step", "sine_bump", "harmonic", "sweep",
              "stepped_sine", "iso8608", "csv", "sequence")

#: Every road parameter (names without the ``road.`` prefix); ``type`` picks which apply.
ROAD_PARAMETERS = [
    ParamSpec("type", "flat", "road kind", choices=ROAD_TYPES),
    ParamSpec("start_m", 0.0, "distance where the road feature starts", min=0.0, max=MAX_DISTANCE_M, unit="m"),
    ParamSpec("height_m", 0.05, "bump peak height (half_sine, step, sine_bump)", min=-1.0, max=1.0, unit="m"),
    ParamSpec("length_m", 3.5, "bump chord / plateau length", min=1e-3, max=1e4, unit="m"),
    ParamSpec("count", 1, "number of bumps in a row", min=1, max=10000),
    ParamSpec("gap_m", 0.0, "flat distance between consecutive bumps", min=0.0, max=MAX_DISTANCE_M, unit="m"),
    ParamSpec("standard_bump", "sweeper_a", "named bump of config/roads/standard_bumps.yaml"),
    ParamSpec("amplitude_m", 0.01, "sine amplitude (harmonic, sweep, stepped_sine)", min=0.0, max=1.0, unit="m"),
    ParamSpec("wavelength_m", 10.0, "harmonic road wavelength; used when frequency_hz is 0", min=1e-3,
              max=MAX_DISTANCE_M, unit="m"),
    ParamSpec("frequency_hz", 0.0, "harmonic excitation frequency at the speed (0: use wavelength_m)",
              min=0.0, max=1000.0, unit="Hz"),
    ParamSpec("f_start_hz", 0.1, "sweep start frequency", min=1e-3, max=1000.0, unit="Hz"),
    ParamSpec("f_end_hz", 20.0, "sweep end frequency", min=1e-3, max=1000.0, unit="Hz"),
    ParamSpec("sweep_duration_s", 60.0, "sweep duration at the speed (at most the longest scenario duration_s)",
              min=1e-3, max=1e5, unit="s"),
    ParamSpec("sweep_law", "linear", "frequency law of the sweep", choices=SWEEP_LAWS),
    ParamSpec("frequencies_hz", [0.5, 1.0, 1.5, 2.0, 4.0, 8.0, 10.0, 12.0, 16.0, 20.0],
              "stepped-sine frequencies, in order", unit="Hz"),
    ParamSpec("cycles_per_step", 20, "whole cycles dwelt at each stepped-sine frequency", min=1),
    ParamSpec("iso_class", "C", "ISO 8608 roughness class", choices=tuple(CLASS_GD_N0_M3)),
    N_MIN,
    N_MAX,
    ParamSpec("n_components", 1000, "number of cosines in the ISO sum", min=1, max=100000),
    FADE_IN,
    GRID_STEP,
    ParamSpec("csv_path", "", "CSV of distance_m,height_m rows (csv)"),
    ParamSpec("segments", [""], "sequence: one 'key=value;key=value' spec per segment, each with "
              "segment_length_m (inf for the last allowed)"),
]
_SPECS = {s.name: s for s in ROAD_PARAMETERS}


def _parse_segment(seg: Any, i: int) -> dict:
    if isinstance(seg, Mapping):
        return dict(seg)
    out: dict[str, Any] = {}
    for item in filter(None, (s.strip() for s in str(seg).split(";"))):
        key, sep, value = item.partition("=")
        if not sep:
            raise ParameterError(f"road.segments[{i}] item {item!r} is not key=value")
        key, value = key.strip(), value.strip()
        default = _SPECS[key].default if key in _SPECS else 0.0
        if isinstance(default, list):
            out[key] = [float(v) for v in value.strip("[]").split(",") if v.strip()]
        elif isinstance(default, str):
            out[key] = value
        elif isinstance(default, int):
            out[key] = int(value)
        else:
            out[key] = float(value)
    return out


def make_road(spec: Mapping[str, Any], speed_mps: float | None = None, seed: int = 0) -> Road:
    """Road from a flat spec (keys of ROAD_PARAMETERS, ``road.`` prefix optional).

    ``speed_mps`` is needed for the time-based types; ``seed`` seeds the ISO road.
    """
    spec = {k.removeprefix("road."): v for k, v in spec.items()}
    seg_specs = spec.pop("segments", None)
    spec.pop("segment_length_m", None)  # consumed by the enclosing sequence
    p = validate_all(ROAD_PARAMETERS, spec)
    kind = p["type"]

    def need_speed() -> float:
        if speed_mps is None:
            raise ParameterError(f"road.type = {kind!r} is defined in time; speed_mps is required")
        return check_positive("speed_mps", speed_mps, "m/s")

    bump = (p["height_m"], p["length_m"], p["start_m"], p["count"], p["gap_m"])
    if kind == "flat":
        return FlatRoad()
    if kind == "half_sine":
        return HalfSineBump(*bump)
    if kind == "step":
        return StepBump(*bump)
    if kind == "sine_bump":
        return SineBump(*bump)
    if kind == "standard_bump":
        return standard_bump(p["standard_bump"], p["start_m"], p["count"], p["gap_m"])
    if kind == "harmonic":
        wavelength = p["wavelength_m"] if p["frequency_hz"] == 0.0 else need_speed() / p["frequency_hz"]
        return Harmonic(p["amplitude_m"], wavelength, p["start_m"])
    if kind == "sweep":
        v = need_speed()
        return SineSweep(p["amplitude_m"], p["f_start_hz"] / v, p["f_end_hz"] / v, v * p["sweep_duration_s"],
                         p["start_m"], p["sweep_law"])
    if kind == "stepped_sine":
        v = need_speed()
        freqs = [check_positive(f"road.frequencies_hz[{i}]", f, "Hz") for i, f in enumerate(p["frequencies_hz"])]
        return SteppedSine(p["amplitude_m"], [f / v for f in freqs], p["cycles_per_step"], p["start_m"])
    if kind == "iso8608":
        return iso8608_road(p["iso_class"], seed, p["n_min_cpm"], p["n_max_cpm"], p["n_components"],
                            p["start_m"], p["fade_in_m"], p["grid_step_m"])
    if kind == "csv":
        return MeasuredProfile(p["csv_path"], p["start_m"])
    # sequence
    segs = [_parse_segment(s, i) for i, s in enumerate(seg_specs or []) if s not in ("", None)]
    built = []
    for i, seg in enumerate(segs):
        if "segment_length_m" not in seg:
            raise ParameterError(f"road.segments[{i}] = {seg!r} lacks segment_length_m")
        length = float(seg["segment_length_m"])
        if check_choice(f"road.segments[{i}].type", seg.get("type", "flat"), ROAD_TYPES) == "sequence":
            raise ParameterError(f"road.segments[{i}].type = 'sequence' is not allowed inside a sequence")
        built.append((make_road(seg, speed_mps, seed + i), length))
    return RoadSequence(built)
