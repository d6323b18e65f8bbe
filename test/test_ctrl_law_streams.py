"""The compiled laws answer exactly what the Python laws answered (issue 31 item 1).

Truth: the recorded streams of test/data/law_streams/ (scripts/capture_law_streams.py),
captured from the Python controllers before the law kernels replaced them: closed-loop
runs on two plants with NaN, inf, out-of-range, missing and bad-period stretches. Fed the
same measurements, every configuration must give the same current, mode, diagnostics and
invalid-input count, bit for bit (NaN where NaN was).
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from suspension_ctrl.law_kernels import LAW_IDS, MEAS_FIELDS, OUT_FIELDS, measurement_vector, step_stream
from suspension_ctrl.measurements import Measurements
from suspension_ctrl.registry import STRATEGIES, make_controller

DT_S = 0.001     # every shipped preset's control_period_s, the period the streams were captured at
STREAMS = sorted((Path(__file__).parent / "data" / "law_streams").glob("*.npz"))


def replay(stream: dict) -> np.ndarray:
    """The (n, 6) outputs of fresh controllers (one per segment) fed the stream's measurements."""
    strategy, params = str(stream["strategy"]), json.loads(str(stream["params"]))
    plants, segments, meas = str(stream["plants"]).split(","), list(stream["segments"]), stream["meas"]
    out = np.empty((len(meas), len(OUT_FIELDS)))
    for plant, start, stop in zip(plants, segments, segments[1:] + [len(meas)]):
        with_ecu = {**params, "ecu.plant_preset": plant} if "ecu.force_scale" in params else params
        controller = make_controller(strategy, with_ecu, DT_S)
        for k in range(start, stop):
            o = controller.step(Measurements(*meas[k].tolist()))
            out[k] = (o.current_a, o.mode, o.estimated_frequency_hz, o.body_velocity_estimate_mps,
                      o.switching_function, controller.invalid_input_count)
    return out


@pytest.mark.parametrize("path", STREAMS, ids=[p.stem for p in STREAMS])
def test_packed_law_in_a_compiled_loop_equals_recorded_python_law(path):
    """What a batch runs: Controller.pack() and law_kernels.step_stream, no Python per step."""
    stream = dict(np.load(path))
    strategy, params = str(stream["strategy"]), json.loads(str(stream["params"]))
    plants, segments, meas = str(stream["plants"]).split(","), list(stream["segments"]), stream["meas"]
    got = np.full((len(meas), len(OUT_FIELDS)), -1.0)
    for plant, start, stop in zip(plants, segments, segments[1:] + [len(meas)]):
        with_ecu = {**params, "ecu.plant_preset": plant} if "ecu.force_scale" in params else params
        law_id, packed_params, state = make_controller(strategy, with_ecu, DT_S).pack()
        step_stream(law_id, packed_params, state, np.ascontiguousarray(meas[start:stop]), got[start:stop])
    assert_same(path.stem, got, stream["out"])


@pytest.mark.parametrize("true_motion", [False, True])
def test_measurement_vector_of_a_sample_row_holds_what_measurements_read(true_motion):
    """Each signal from the row's slot of the same name; the true motion NaN unless read, as Measurements.from_state."""
    names = MEAS_FIELDS[1:]
    row = np.arange(3.0, 3.0 + 2 * len(names), 0.5)          # a row with other fields between the signals
    slots = [2 + 3 * j for j in range(len(names))]
    sample = {name: row[slot] for name, slot in zip(names, slots)}
    expected = Measurements.from_state(sample, DT_S, true_motion)
    got = measurement_vector(row, slots, DT_S, true_motion)
    assert np.array_equal(got, [getattr(expected, f) for f in MEAS_FIELDS], equal_nan=True)
    assert np.isnan(got[-1]) != true_motion


def test_every_law_has_streams():
    strategies = {str(np.load(p)["strategy"]) for p in STREAMS}
    assert strategies == set(STRATEGIES) == set(LAW_IDS)
    assert MEAS_FIELDS[0] == "dt_s"


@pytest.mark.parametrize("path", STREAMS, ids=[p.stem for p in STREAMS])
def test_compiled_law_equals_recorded_python_law(path):
    stream = dict(np.load(path))
    expected = stream["out"]
    assert (expected[:, 1] == 3).sum() > 20          # the fail-safe is in the stream
    assert_same(path.stem, replay(stream), expected)


def assert_same(name: str, got: np.ndarray, expected: np.ndarray) -> None:
    """Every output field bit for bit, NaN where NaN; the first difference named."""
    for j, field in enumerate(OUT_FIELDS):
        same = (got[:, j] == expected[:, j]) | (np.isnan(got[:, j]) & np.isnan(expected[:, j]))
        first = int(np.argmin(same))
        assert same.all(), f"{name}: {field} differs first at step {first}: {got[first, j]!r} != {expected[first, j]!r}"


def test_a_law_switched_to_continues_the_estimators_it_shares():
    """Skyhook for 300 steps, then continuous Skyhook taking its controller over: the body velocity (the
    same integrator) and the invalid-input count continue as if continuous Skyhook had run from the start.
    """
    samples = [Measurements(DT_S, math.nan if k == 100 else math.sin(0.01 * k), 0.01 * math.cos(0.02 * k),
                            0.1 * math.sin(0.02 * k), 0.0) for k in range(600)]
    first = make_controller("skyhook", None, DT_S)
    for m in samples[:300]:
        first.step(m)
    switched = make_controller("continuous_skyhook", None, DT_S, previous=first)
    reference = make_controller("continuous_skyhook", None, DT_S)
    for m in samples[:300]:
        reference.step(m)
    for m in samples[300:]:
        assert switched.step(m) == reference.step(m)
    assert switched.invalid_input_count == reference.invalid_input_count == 1
