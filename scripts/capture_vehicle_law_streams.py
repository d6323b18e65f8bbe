"""Record what the vehicle controllers read and answered in closed-loop runs: test/data/vehicle_law_streams/.

How the test data of ``test/test_vehicle_laws.py`` (the recorded streams) was made, kept so
that it can be remade and read; the vehicle sibling of ``scripts/capture_law_streams.py``.
For the shipped vehicle presets (``config/vehicle_controllers/``), the ``corner`` strategy
with several quarter-car laws (switching, FEB, force-tracking with and without the coil-lag
inverse, true-motion variants) and modal Skyhook with the corners' coil-lag inverse, a
closed-loop offline run of ``braking_over_bumps`` and of ``cornering`` (a fresh controller
each), the controller's four currents driving the vehicle. Into the signals the controller
reads, stretches of NaN, +-inf, values beyond the plausible range (a_x, a_y: +-100 m/s^2,
which nothing checks) and a missing state (every signal NaN) are written, each kind meeting
each signal in turn, so that the fail-safe and the estimators' resumption are in the stream.
The ``swap`` stream changes strategy during a run as the node does at run time (a new
controller from the next state).

Each ``<name>.npz`` holds ``signals`` (JSON list: :attr:`VehicleController.signals` of every
segment's controller, the same for all of one stream but ``swap``: the union, in order),
``x`` (n, len(signals): what the controller read, NaN where a segment's controller does not
read the signal), ``out`` (n, 15: four currents [A], four modes, each corner's invalid-input
count, the three modal velocities or NaN), ``segments`` (first row of each segment: a fresh
controller each) and ``configs`` (JSON list per segment: strategy, control period, flat params).

The streams were captured from the Python vehicle laws before the compiled vehicle kernel
replaced them (2026-12-22, HEAD 2145ba4: ``PYTHONPATH=<an archive of 2145ba4>``, this script copied
in); rerunning it on the current tree records the compiled ones.

Run: ``.venv/bin/python scripts/capture_vehicle_law_streams.py [--out test/data/vehicle_law_streams] [--steps 2000]``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from suspension_common.params import validate_all
from suspension_ctrl.sensor_ranges import SPECS as RANGE_SPECS, sensor_ranges
from suspension_ctrl.vehicle import load_vehicle_controller_preset, make_vehicle_controller
from suspension_sim.vehicle import VEHICLE_FIELDS, VehicleSimulation
from suspension_sim.vehicle.scenario import load_vehicle_scenario

SCENARIOS = ("braking_over_bumps", "cornering")
_CORNER = {"corner_strategy": "continuous_skyhook", "i_min_a": 0.0, "i_max_a": 2.5, "failsafe_current_a": 1.25,
           "ecu.plant_preset": "sedan_mr"}
#: name -> list of segments (preset or strategy, overridden parameters, first step of the segment in each run).
STREAMS = {
    "passive": [("vehicle_passive", {}, 0)],
    "corner_continuous_skyhook": [("vehicle_corner_skyhook", {}, 0)],
    "corner_skyhook": [("corner", {**_CORNER, "corner_strategy": "skyhook"}, 0)],
    "corner_feb": [("corner", {**_CORNER, "corner_strategy": "feb"}, 0)],
    "corner_mix1_velocity": [("corner", {**_CORNER, "corner_strategy": "mix1", "mix1.variant": "velocity"}, 0)],
    "corner_groundhook_true_velocity": [("corner", {**_CORNER, "corner_strategy": "groundhook",
                                                    "use_true_velocity": True}, 0)],
    "corner_hybrid_compensate_lag": [("corner", {**_CORNER, "corner_strategy": "hybrid", "ecu.compensate_lag": True},
                                      0)],
    "corner_clipped_lqr": [("corner", {**_CORNER, "corner_strategy": "clipped_lqr"}, 0)],
    "corner_pdd": [("corner", {**_CORNER, "corner_strategy": "pdd"}, 0)],
    "modal_skyhook": [("vehicle_modal_skyhook", {}, 0)],
    "modal_skyhook_ff": [("vehicle_modal_skyhook_ff", {}, 0)],
    "modal_skyhook_ff_compensate_lag": [("vehicle_modal_skyhook_ff", {"ecu.compensate_lag": True}, 0)],
    "swap": [("vehicle_modal_skyhook_ff", {}, 0), ("corner", {**_CORNER, "corner_strategy": "feb"}, 700),
             ("vehicle_modal_skyhook", {}, 1300)],
}
FAULT_KINDS = ("nan", "inf", "-inf", "above", "below", "missing")
FAULT_FIRST_STEP, FAULT_SPACING, FAULT_STEPS = 150, 40, (1, 3, 9)
UNCHECKED_LIMIT = 100.0        # a_x, a_y [m/s^2]: an implausible level nothing checks


def _config(preset: str, overrides: dict) -> tuple[str, float, dict]:
    if preset.startswith("vehicle_"):
        strategy, period_s, params = load_vehicle_controller_preset(preset)
        return strategy, period_s, {**dict(params), **overrides}
    return preset, 0.001, dict(overrides)


def _ranges(params: dict) -> dict[str, tuple[float, float]]:
    """The plausible ranges the controller checks its corner signals (and modal Skyhook its accelerometers) against."""
    return sensor_ranges(validate_all(RANGE_SPECS, {k: v for k, v in params.items() if k.startswith("sensor_range.")}))


def _fault(x: np.ndarray, k: int, signals: tuple[str, ...], ranges: dict) -> None:
    """Write the fault scheduled at step ``k`` into ``x`` (the controller's ``signals``, in their order)."""
    j, offset = divmod(k - FAULT_FIRST_STEP, FAULT_SPACING)
    if k < FAULT_FIRST_STEP or offset >= FAULT_STEPS[j % len(FAULT_STEPS)] or x.size == 0:
        return
    kind = FAULT_KINDS[j % len(FAULT_KINDS)]
    if kind == "missing":
        x[:] = math.nan
        return
    i = (j + j // len(FAULT_KINDS)) % x.size          # each block of kinds shifted by one signal
    field = signals[i].partition("_")[2]
    lo, hi = (-UNCHECKED_LIMIT, UNCHECKED_LIMIT) if signals[i] in ("a_x_mps2", "a_y_mps2") else ranges[field]
    x[i] = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "above": 1.5 * hi, "below": 1.5 * lo}[kind]


def _invalid_counts(controller) -> list[int]:
    """Each corner's invalid-input count (the Python laws of 2145ba4 kept them in four corner controllers)."""
    if hasattr(controller, "invalid_input_counts"):
        return list(controller.invalid_input_counts)
    return [c.invalid_input_count for c in controller.corners]


def capture(segments: list, steps: int) -> dict:
    """The stream of one list of segments over every scenario of SCENARIOS."""
    configs = [_config(preset, overrides) for preset, overrides, _ in segments]
    signals: list[str] = []
    for strategy, period_s, params in configs:
        for s in make_vehicle_controller(strategy, params, period_s).signals:
            if s not in signals:
                signals.append(s)
    xs, outs, starts = [], [], []
    for name in SCENARIOS:
        sc = load_vehicle_scenario(name)
        sim = VehicleSimulation(sc.params, sc.run)
        index = [VEHICLE_FIELDS.index(s) for s in signals]
        controller = None
        for k in range(steps):
            for (strategy, period_s, params), (_, _, first) in zip(configs, segments):
                if k == first:
                    controller = make_vehicle_controller(strategy, params, period_s)
                    step = controller.bind(controller.signals)
                    mine = [signals.index(s) for s in controller.signals]
                    ranges = _ranges(params)
                    starts.append(len(xs))
            x = np.full(len(signals), math.nan)
            read = sim.values[index][mine]
            _fault(read, k, controller.signals, ranges)
            x[mine] = read
            currents = np.asarray(step(read.copy()), dtype=float)
            modal = getattr(controller, "modal_velocities", [math.nan] * 3)
            xs.append(x)
            outs.append([*currents, *controller.last_modes.tolist(), *_invalid_counts(controller), *modal])
            sim.advance(currents)
    return {"signals": np.array(json.dumps(signals)), "x": np.array(xs), "out": np.array(outs, dtype=np.float64),
            "segments": np.array(starts, dtype=np.int64),
            "configs": np.array(json.dumps([{"strategy": s, "control_period_s": p, "params": v}
                                            for s, p, v in configs] * len(SCENARIOS)))}


def main(argv=None) -> int:
    """Write one npz per stream into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="test/data/vehicle_law_streams", help="output folder")
    parser.add_argument("--steps", type=int, default=2000, help="steps per scenario (default 2000)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, segments in STREAMS.items():
        data = capture(segments, args.steps)
        np.savez_compressed(out / f"{name}.npz", **data)
        failsafe = int(np.sum(data["out"][:, 4:8] == 3))
        print(f"{name}: {len(data['x'])} steps, {failsafe} corner fail-safe answers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
