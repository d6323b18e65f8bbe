"""Record what the controllers read and answered in closed-loop runs: the law streams of test/data/law_streams/.

How the test data of ``test/test_ctrl_law_streams.py`` was made (kept so that it can be
remade and read): for every shipped controller preset of ``config/controllers/`` and a
few options the presets leave off (true velocity, the Mix-1 velocity form, the coil-lag
inverse), a closed-loop offline run of ``mr_test2_iso_d`` (ISO 8608 class D at 60 km/h)
on ``sedan_mr`` and on ``wishbone`` (lever 0.5; the force laws' ECU model is then that
plant's), the controller's current driving the plant. Into the measurements the
controller reads, stretches of NaN, +-inf, values beyond the preset's plausible range, a
missing state (every signal NaN) and an implausible control period are written, so that
the fail-safe path and the estimators' resumption after it are in the stream.

Each ``<name>.npz`` holds ``meas`` (n, 8: dt_s and the Measurements signals in their
declared order, as the controller received them), ``out`` (n, 6: current_a, mode,
estimated_frequency_hz, body_velocity_estimate_mps, switching_function,
invalid_input_count, as it answered), ``segments`` (the first row of each plant's run: a
fresh controller each), ``strategy`` and ``params`` (JSON of the flat law parameters).

The streams were captured from the Python laws before the compiled kernels replaced
them (2026-12-22); rerunning this script now records the compiled controllers.

Run: ``.venv/bin/python scripts/capture_law_streams.py [--out test/data/law_streams] [--steps 1500]``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from suspension_ctrl.measurements import Measurements
from suspension_ctrl.registry import law_specs, load_controller_preset, make_controller, preset_path
from suspension_sim.plant_factory import make_simulation
from suspension_sim.scenario import load_scenario

SCENARIO = "mr_test2_iso_d"
PLANTS = ("sedan_mr", "wishbone")
PRESETS = ("passive", "mix1", "feb", "skyhook", "groundhook", "add", "sh_add", "continuous_skyhook",
           "continuous_groundhook", "hybrid", "clipped_lqr", "pdd")
#: Streams beyond the presets: name -> (preset, overridden parameters).
VARIANTS = {
    "skyhook_true_velocity": ("skyhook", {"use_true_velocity": True}),
    "groundhook_true_velocity": ("groundhook", {"use_true_velocity": True}),
    "mix1_velocity": ("mix1", {"mix1.variant": "velocity"}),
    "hybrid_compensate_lag": ("hybrid", {"ecu.compensate_lag": True}),
    "clipped_lqr_true_velocity": ("clipped_lqr", {"use_true_velocity": True}),
}
SIGNALS = tuple(f.name for f in dataclasses.fields(Measurements))   # dt_s first
#: Faults written into the stream: (first step, steps, kind); every kind meets each signal in turn.
FAULT_KINDS = ("nan", "inf", "-inf", "above", "below", "missing", "period")
FAULT_FIRST_STEP, FAULT_SPACING, FAULT_STEPS = 200, 30, (1, 3, 8)


def _faulted(m: Measurements, k: int, ranges: dict) -> Measurements:
    """``m`` with the fault scheduled at step ``k`` written into it (``m`` itself if none)."""
    j, offset = divmod(k - FAULT_FIRST_STEP, FAULT_SPACING)
    if k < FAULT_FIRST_STEP or offset >= FAULT_STEPS[j % len(FAULT_STEPS)]:
        return m
    kind = FAULT_KINDS[j % len(FAULT_KINDS)]
    field = SIGNALS[1 + (j + j // len(FAULT_KINDS)) % (len(SIGNALS) - 1)]   # each block of kinds shifted by one
    if kind == "missing":
        return Measurements(m.dt_s)
    if kind == "period":
        return dataclasses.replace(m, dt_s=2.0)
    lo, hi = ranges.get(field, (-1.0, 1.0))
    value = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "above": 1.5 * hi, "below": 1.5 * lo}[kind]
    return dataclasses.replace(m, **{field: value})


def capture(preset: str, overrides: dict, steps: int) -> dict:
    """The stream of one controller configuration over every plant of PLANTS."""
    strategy, dt_s, flat = load_controller_preset(preset)
    params = {**dict(flat), **overrides}
    meas, out, segments = [], [], []
    for plant in PLANTS:
        if "ecu.plant_preset" in {s.name for s in law_specs(strategy)}:
            params_here = {**params, "ecu.plant_preset": plant}
        else:
            params_here = params
        controller = make_controller(strategy, params_here, dt_s)
        ranges = controller.ranges
        scenario = dataclasses.replace(load_scenario(SCENARIO), plant=plant)
        sim = make_simulation(scenario)
        segments.append(len(meas))
        for k in range(steps):
            m = _faulted(Measurements.from_state(sim.sample(), dt_s, controller.true_motion), k, ranges)
            o = controller.step(m)
            meas.append([getattr(m, f) for f in SIGNALS])
            out.append([o.current_a, o.mode, o.estimated_frequency_hz, o.body_velocity_estimate_mps,
                        o.switching_function, controller.invalid_input_count])
            sim.advance(o.current_a)
        params_json = json.dumps({key: params_here[key] for key in sorted(params_here)
                                  if key != "ecu.plant_preset"})
    return {"meas": np.array(meas, dtype=np.float64), "out": np.array(out, dtype=np.float64),
            "segments": np.array(segments, dtype=np.int64), "strategy": np.array(strategy),
            "params": np.array(params_json), "plants": np.array(",".join(PLANTS))}


def main(argv=None) -> int:
    """Write one npz per stream into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="test/data/law_streams", help="output folder")
    parser.add_argument("--steps", type=int, default=1500, help="steps per plant (default 1500)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    streams = {name: (str(preset_path(name)), {}) for name in PRESETS}
    streams.update({name: (str(preset_path(preset)), overrides) for name, (preset, overrides) in VARIANTS.items()})
    for name, (preset, overrides) in streams.items():
        data = capture(preset, overrides, args.steps)
        np.savez_compressed(out / f"{name}.npz", **data)
        failsafe = int(data["out"][-1, 5])
        print(f"{name}: {len(data['meas'])} steps, {failsafe} fail-safe steps in the last segment")
    return 0


if __name__ == "__main__":
    sys.exit(main())
