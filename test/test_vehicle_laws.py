"""Vehicle-level laws (suspension_ctrl.vehicle) against independent truth: rigid-body kinematics, the quarter car.

And the compiled vehicle kernel (law_kernels.vehicle_controller_step) against the streams the
Python laws it replaced recorded (test/data/vehicle_law_streams/, scripts/capture_vehicle_law_streams.py).
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from suspension_common.params import ParameterError, config_path, load_params_file
from suspension_ctrl.measurements import MODE_CONTINUOUS, MODE_FAILSAFE, MODE_HARD, Measurements
from suspension_ctrl.registry import make_controller
from suspension_ctrl.vehicle import (VEHICLE_SIGNALS, VehicleGeometry, load_vehicle_controller_preset,
                                     make_vehicle_controller, vehicle_controller_from_preset)
from suspension_ctrl.vehicle.geometry import CORNERS, SPECS as GEOMETRY_SPECS
from suspension_sim.road import FlatRoad, HalfSineBump
from suspension_sim.road.speed import SpeedProfile
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario
from suspension_sim.vehicle import (VEHICLE_FIELDS, HandlingInput, Manoeuvre, TwoTrackRoad, VehicleParams, VehicleRun,
                                    load_vehicle_preset, run_vehicle_offline)
from suspension_sim.plant import kernel

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_vehicle_geometry import link_forces, steady  # noqa: E402

DT = 0.001
DEFAULTS = {s.name: s.default for s in GEOMETRY_SPECS}
PRESETS = ("vehicle_passive", "vehicle_corner_skyhook", "vehicle_modal_skyhook", "vehicle_modal_skyhook_ff")
STREAMS = Path(__file__).parent / "data" / "vehicle_law_streams"
#: The recorded streams (scripts/capture_vehicle_law_streams.py STREAMS).
STREAM_NAMES = ("passive", "corner_continuous_skyhook", "corner_skyhook", "corner_feb", "corner_mix1_velocity",
                "corner_groundhook_true_velocity", "corner_hybrid_compensate_lag", "corner_clipped_lqr", "corner_pdd",
                "modal_skyhook", "modal_skyhook_ff", "modal_skyhook_ff_compensate_lag", "swap")


class _SameUnderEveryWheel(TwoTrackRoad):
    """One road under all four wheels at once (no wheelbase delay): the decoupled vehicle's input."""

    def corner_heights_m(self, x_m):
        z = self.left.height_m(np.asarray(x_m, dtype=float))
        return np.stack([z, z, z, z])


def short_braking_run(duration_s: float = 2.0) -> VehicleRun:
    """Braking at 0.5 g over a bump under the left wheels: heave, pitch and roll at once."""
    return VehicleRun(TwoTrackRoad(HalfSineBump(0.04, 1.0, 8.0), FlatRoad(), 2.8), SpeedProfile([0.0], [12.0]),
                      HandlingInput([Manoeuvre("ramp_hold", "longitudinal", -4.9, 0.3, 0.2)]), duration_s=duration_s)


def test_accelerometer_solve_recovers_imposed_rigid_body_accelerations():
    """Three accelerometers anywhere (not on one line): z'' - x theta'' + y phi'' at each, solved back exactly."""
    rng = np.random.default_rng(3)
    g = VehicleGeometry.from_values({**DEFAULTS, "vehicle.accelerometer_x_m": [1.1, 0.9, -1.3],
                                     "vehicle.accelerometer_y_m": [0.5, -0.6, 0.2]})
    for _ in range(20):
        heave, pitch, roll = rng.normal(size=3) * (3.0, 2.0, 4.0)
        a = [heave - x * pitch + y * roll for x, y in ((1.1, 0.5), (0.9, -0.6), (-1.3, 0.2))]
        assert np.allclose(g.modal_accelerations(a), [heave, pitch, roll], rtol=0, atol=1e-12)


def test_accelerometer_solve_reads_the_plants_body_accelerations():
    """On the simulated car the three strut-top accelerations give the plant's own heave, pitch, roll accelerations."""
    traj = run_vehicle_offline(load_vehicle_preset("vehicle_sedan"), short_braking_run(), lambda v: 0.5)
    g = VehicleGeometry.from_values(DEFAULTS)       # the sedan's strut tops
    a = np.stack([traj[f"{c}_a_s_mps2"] for c in ("fl", "fr", "rl")])
    modal = g.modal_accelerations(a)
    for row, name in zip(modal, ("heave_acc_mps2", "pitch_acc_radps2", "roll_acc_radps2")):
        assert np.max(np.abs(traj[name])) > 0.1
        assert np.allclose(row, traj[name], rtol=0, atol=1e-9 * np.max(np.abs(traj[name]))), name


def test_pure_heave_gives_zero_pitch_and_roll_estimates():
    c = make_vehicle_controller("modal_skyhook", None, DT)
    step = c.bind(VEHICLE_SIGNALS)
    values = np.zeros(len(VEHICLE_SIGNALS))
    heave = []
    rate = [VEHICLE_SIGNALS.index(f"{k}_v_def_mps") for k in ("fl", "fr", "rl", "rr")]
    for k in range(3000):
        w = 2 * math.pi * 1.5 * k * DT
        values[:3] = 2.0 * math.cos(w)           # the same at all three accelerometers
        values[rate] = 0.1 * math.sin(w)         # and the same deflection rate at every corner
        currents = step(values)
        heave.append(c.modal_velocities[0])
        assert np.all(np.abs(c.modal_velocities[1:]) < 1e-15)       # zero to round-off of the 3 x 3 solve
        assert np.allclose(currents, currents[0], rtol=1e-9, atol=0)  # so every corner is asked the same
    # and the heave estimate is the integral: amplitude 2 / (2 pi 1.5) within the integrator's 0.1 Hz error
    assert max(heave[1000:]) == pytest.approx(2.0 / (2 * math.pi * 1.5), rel=0.02)


def test_modal_skyhook_with_the_corner_equivalent_gains_is_skyhook_at_every_corner():
    """Gains c (4, sum x^2, sum y^2) on a CG-centred layout: each corner asks c times its own body velocity.

    The quarter-car continuous Skyhook at zeta 1 (c = 2 sqrt(k_w m_s)) fed each corner's rigid-body
    velocity z' - x theta' + y phi' (of the modal law's own estimates) then commands the same currents.
    """
    c = 2.0 * math.sqrt(43200.0 * 415.0)                   # sedan_mr: wheel rate, sprung mass
    xy = [(1.4, 0.775), (1.4, -0.775), (-1.4, 0.775), (-1.4, -0.775)]
    gains = {"modal_skyhook.heave_n_s_per_m": 4 * c, "modal_skyhook.pitch_n_m_s_per_rad": c * sum(x * x for x, _ in xy),
             "modal_skyhook.roll_n_m_s_per_rad": c * sum(y * y for _, y in xy)}
    modal = make_vehicle_controller("modal_skyhook", gains, DT)
    step = modal.bind(VEHICLE_SIGNALS)
    corners = [make_controller("continuous_skyhook", {"use_true_velocity": True}, DT) for _ in xy]
    rng = np.random.default_rng(5)
    values = np.zeros(len(VEHICLE_SIGNALS))
    hard = 0
    for k in range(2000):
        w = 2 * math.pi * k * DT
        heave, pitch, roll = 3.0 * math.sin(1.3 * w), 2.0 * math.sin(0.9 * w + 1.0), 4.0 * math.sin(1.7 * w + 2.0)
        values[:3] = [heave - x * pitch + y * roll for x, y in xy[:3]]
        values[3:11] = rng.normal(scale=(0.01,) * 4 + (0.2,) * 4)          # deflections and their rates
        currents = step(values)
        v = modal.modal_velocities
        expected = [q.step(Measurements(DT, z_def_m=values[3 + i], v_def_mps=values[7 + i],
                                        v_s_mps=v[0] - x * v[1] + y * v[2])).current_a
                    for i, (q, (x, y)) in enumerate(zip(corners, xy))]
        assert np.allclose(currents, expected, rtol=1e-9, atol=1e-12), k
        hard += int(np.count_nonzero(currents > 0.0))
    assert hard > 1000                     # the damper is really worked at every corner


def test_modal_skyhook_with_zero_gains_is_passive_at_its_soft_current():
    car, run = load_vehicle_preset("vehicle_sedan"), short_braking_run()
    zero = {"i_min_a": 0.3, "modal_skyhook.heave_n_s_per_m": 0.0, "modal_skyhook.pitch_n_m_s_per_rad": 0.0,
            "modal_skyhook.roll_n_m_s_per_rad": 0.0}
    modal = make_vehicle_controller("modal_skyhook", zero, DT)
    passive = make_vehicle_controller("passive", {"i_min_a": 0.3, "passive.current_a": 0.3}, DT)
    a = run_vehicle_offline(car, run, modal.bind(VEHICLE_FIELDS))
    b = run_vehicle_offline(car, run, passive.bind(VEHICLE_FIELDS))
    assert np.array_equal(a.values, b.values)
    assert np.all(a["fl_command_a"][1:] == 0.3)        # sample 0 holds the plant's initial command
    # with its gains the same run is not passive
    c = run_vehicle_offline(car, run, make_vehicle_controller("modal_skyhook", {"i_min_a": 0.3}, DT)
                            .bind(VEHICLE_FIELDS))
    assert np.max(c["fl_command_a"]) > 1.0


def test_corner_law_on_the_decoupled_vehicle_is_the_quarter_car_closed_loop():
    """CG at mid-wheelbase, m = 4 m_s, one road under every wheel: each corner with its law is the quarter car."""
    road = {"type": "half_sine", "height_m": 0.05, "length_m": 3.5, "start_m": 2.0, "count": 2, "gap_m": 5.0}
    quarter = run_offline(Scenario("t1", "sedan_mr", road, speed_mps=20 / 3.6, duration_s=3.0),
                          make_controller("continuous_skyhook", None, DT))
    run = VehicleRun(_SameUnderEveryWheel(HalfSineBump(0.05, 3.5, 2.0, 2, 5.0), FlatRoad(), 2.8),
                     SpeedProfile([0.0], [20 / 3.6]), duration_s=3.0)
    traj = run_vehicle_offline(load_vehicle_preset("vehicle_sedan"), run,
                               make_vehicle_controller("corner", {"corner_strategy": "continuous_skyhook"}, DT)
                               .bind(VEHICLE_FIELDS))
    assert len(set(quarter["command_a"].tolist())) > 100       # the law really works the damper
    for corner in ("fl", "fr", "rl", "rr"):
        mine = traj.corner(corner)
        for field in kernel.OUT_FIELDS:
            assert np.array_equal(mine[field], quarter[field]), (corner, field)


def test_feedforward_load_transfer_is_the_plants_steady_state():
    """The ECU's predicted load change per corner (a_x and a_y) is the plant's steady dynamic tire load.

    Without link geometry the suspension carries the whole transfer. On linear-damper corners
    (the MR damper's stiffness terms would hold part of the load).
    """
    d = dict(load_params_file(config_path("vehicles", "vehicle_sedan.yaml")))
    car = VehicleParams.from_params({**d, "corners": {"front": "sedan_linear", "rear": "sedan_linear"}})
    # each axle's roll stiffness: suspension (k_w / 2 + k_bar) t^2 and tires k_t t^2 / 2 in series
    axle = [(k * t, k_tire) for k, t, k_tire in ((43200.0 / 2 + 10000.0, 1.55 ** 2, 225000.0 * 1.55 ** 2 / 2),
                                                  (43200.0 / 2 + 4000.0, 1.55 ** 2, 225000.0 * 1.55 ** 2 / 2))]
    front, rear = (s * t / (s + t) for s, t in axle)
    g = VehicleGeometry.from_values({**DEFAULTS, "vehicle.roll_stiffness_front_share": front / (front + rear)})
    a_x, a_y = -3.0, 4.0
    run = VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=8.0, handling=HandlingInput(
        [Manoeuvre("ramp_hold", "longitudinal", a_x, 0.0, 0.5), Manoeuvre("ramp_hold", "lateral", a_y, 0.0, 0.5)]))
    traj = run_vehicle_offline(car, run, lambda v: 1.0)
    plant = np.array([traj[f"{c}_tire_force_n"][-1] for c in ("fl", "fr", "rl", "rr")])
    # slowest mode 1.9 1/s (test_vehicle_plant): e^(-1.9 x 7.5) = 6e-7 of the transient left
    assert np.allclose(g.suspension_load_transfer_n(a_x, a_y), plant, rtol=1e-5, atol=0)


@pytest.mark.parametrize("a_x, a_y", [(-6.0, 0.0), (3.0, 0.0), (0.0, 4.0)])
def test_feedforward_leaves_out_what_the_links_carry(a_x, a_y):
    """With roll centres and anti fractions, the ECU's load change is the plant's steady suspension force change.

    The plant's: tire load change less link force (linear dampers: no damper force at rest).
    Longitudinal (braking, then driving), per corner: the tires carry m a_x h / L, each axle's
    links their anti fraction of it. Lateral, both axles together (the moment sum of t_c / 2
    x the change, right +): the tires carry the whole m a_y h, the links F_y,i h_i, so the
    suspensions carry m a_y (h - h_rc) whatever the tire rates; the split between the axles is
    the ECU's roll-share calibration.
    """
    geometry = {"roll_centre_front_m": 0.06, "roll_centre_rear_m": 0.12, "anti_dive_front": 0.3,
                "anti_lift_rear": 0.2, "anti_lift_front": 0.1, "anti_squat_rear": 0.4}
    body = {"cg_to_front_axle_m": 1.18, "track_rear_m": 1.50}
    v, last = steady(geometry, a_x, a_y, **body)
    plant = np.array([last[f"{c}_tire_force_n"] for c in CORNERS]) - link_forces(v, a_x, a_y)
    g = VehicleGeometry.from_values({**DEFAULTS, **{f"vehicle.{k}": x for k, x in {**geometry, **body}.items()}})
    ecu = g.suspension_load_transfer_n(a_x, a_y)
    if a_y == 0.0:
        np.testing.assert_allclose(ecu, plant, rtol=1e-6)
    else:
        arm = np.array([-1.55, 1.55, -1.50, 1.50]) / 2
        assert arm @ ecu == pytest.approx(arm @ plant, rel=1e-6)
        h_rc = ((2.8 - 1.18) * 0.06 + 1.18 * 0.12) / 2.8
        assert arm @ ecu == pytest.approx(1660.0 * a_y * (0.55 - h_rc), rel=1e-12)   # less than m a_y h


def test_feedforward_asks_nothing_under_braking_when_the_links_carry_all_of_it():
    """Anti-dive and anti-lift 1: the springs carry none of the braking transfer, so the feed-forward is silent.

    Braking over a bump (the modal sky forces work): the feed-forward law's currents are the
    plain modal Skyhook's bit for bit; with half the transfer on the springs they are not.
    """
    car = load_vehicle_preset("vehicle_sedan")
    run = short_braking_run(1.0)

    def currents(gain: float, anti: float) -> np.ndarray:
        values = {"modal_skyhook.feedforward_gain": gain, "vehicle.anti_dive_front": anti,
                  "vehicle.anti_lift_rear": anti}
        traj = run_vehicle_offline(car, run, make_vehicle_controller("modal_skyhook", values, DT).bind(VEHICLE_FIELDS))
        return np.stack([traj[f"{c}_command_a"] for c in CORNERS])

    plain = currents(0.0, 1.0)
    assert np.array_equal(currents(1.0, 1.0), plain)
    assert not np.array_equal(currents(1.0, 0.5), plain)


def test_feedforward_stiffens_the_corners_while_the_body_rolls_in():
    """Step steer on a flat road: with the feed-forward the body rolls in less quickly than without."""
    car = load_vehicle_preset("vehicle_sedan")
    run = VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=1.0,
                     handling=HandlingInput([Manoeuvre("ramp_hold", "lateral", 5.0, 0.1, 0.2)]))
    peaks = {}
    for gain in (0.0, 1.0):
        c = make_vehicle_controller("modal_skyhook", {"modal_skyhook.feedforward_gain": gain}, DT)
        peaks[gain] = np.max(np.abs(run_vehicle_offline(car, run, c.bind(VEHICLE_FIELDS))["roll_rate_radps"]))
    assert peaks[1.0] < 0.9 * peaks[0.0]


@pytest.mark.parametrize("preset", PRESETS)
def test_a_bound_law_runs_compiled_bit_for_bit_the_stepped_loop(preset):
    """run_vehicle_offline runs a bound law inside its compiled loop; wrapped in a lambda it is stepped from Python.

    Both give the same record byte for byte and leave the law's state the same (its
    integrators, fail-safe counts); so do constant currents (HeldCommands), out-of-range and
    NaN ones included (clamped and counted alike), over more than one road block.
    """
    from suspension_sim.vehicle.simulation import HeldCommands, VehicleSimulation
    car = load_vehicle_preset("vehicle_sedan")
    run = short_braking_run(1.5)
    assert run.n_steps > VehicleSimulation.ROAD_BLOCK_STEPS
    compiled, stepped = vehicle_controller_from_preset(preset), vehicle_controller_from_preset(preset)
    law = stepped.bind(VEHICLE_FIELDS)
    a = run_vehicle_offline(car, run, compiled.bind(VEHICLE_FIELDS))
    b = run_vehicle_offline(car, run, lambda values: law(values))
    assert a.values.tobytes() == b.values.tobytes()
    assert compiled.pack()[2].tobytes() == stepped.pack()[2].tobytes()
    for currents in (0.7, [0.1, 5.0, math.nan, -1.0]):
        held = np.empty(4)
        held[:] = currents
        a = run_vehicle_offline(car, run, HeldCommands(currents))
        b = run_vehicle_offline(car, run, lambda values: held)
        assert a.values.tobytes() == b.values.tobytes(), currents
    fast, slow = VehicleSimulation(car, run), VehicleSimulation(car, run)
    fast.run_periods(HeldCommands(held), np.empty((run.n_steps + 1, a.values.shape[1])))
    for _ in range(run.n_steps):
        slow.advance(held)
    assert fast.clamp_count == slow.clamp_count == 3 * run.n_steps      # 5 A, NaN and -1 A each period


@pytest.mark.parametrize("preset", PRESETS)
def test_every_vehicle_preset_runs_within_its_limits(preset):
    car = load_vehicle_preset("vehicle_sedan")
    _, _, params = load_vehicle_controller_preset(preset)
    lo, hi = car.current_ranges_a[0]               # the sedan's MR dampers (SPEC sec. 5: 0-2.5 A)
    assert (params["i_min_a"], params["i_max_a"]) == (lo, hi) and lo <= params["failsafe_current_a"] <= hi
    c = vehicle_controller_from_preset(preset)
    traj = run_vehicle_offline(car, short_braking_run(1.0), c.bind(VEHICLE_FIELDS))
    commands = np.stack([traj[f"{k}_command_a"] for k in ("fl", "fr", "rl", "rr")])
    assert np.all((commands >= lo) & (commands <= hi))
    assert c.invalid_input_counts == (0, 0, 0, 0)
    assert c.last_modes.dtype == np.uint8 and c.last_modes.shape == (4,)


def test_a_missing_or_implausible_signal_fails_safe_at_the_corners_that_need_it():
    c = make_vehicle_controller("modal_skyhook", None, DT)
    step = c.bind([s for s in VEHICLE_SIGNALS if s != "rl_a_s_mps2"])     # one accelerometer missing
    assert step(np.zeros(len(VEHICLE_SIGNALS) - 1)).tolist() == [1.25] * 4
    assert c.last_modes.tolist() == [MODE_FAILSAFE] * 4
    # a NaN sample is not fed to the body-motion integrators: the next valid one is controlled again
    full = c.bind(VEHICLE_SIGNALS)
    bad = np.zeros(len(VEHICLE_SIGNALS))
    bad[0] = math.nan
    assert full(bad).tolist() == [1.25] * 4
    assert full(np.zeros(len(VEHICLE_SIGNALS))).tolist() == [0.0] * 4 and np.all(np.isfinite(c.modal_velocities))
    # a vector shorter than its columns say: the signals beyond it read as missing (no read past its end)
    short = c.bind_columns(np.array([0, 1, 2, *[10 ** 9] * (len(VEHICLE_SIGNALS) - 3)]))
    assert short(np.zeros(3)).tolist() == [1.25] * 4 and c.last_modes.tolist() == [MODE_FAILSAFE] * 4
    corner = make_vehicle_controller("corner", {"corner_strategy": "continuous_skyhook"}, DT)
    values = np.zeros(len(corner.signals))
    values[corner.signals.index("fr_a_s_mps2")] = 1e6                  # beyond the accelerometer's range
    currents = corner.bind(corner.signals)(values)
    assert currents[1] == 1.25 and corner.last_modes[1] == MODE_FAILSAFE and corner.last_modes[0] != MODE_FAILSAFE


def test_bad_parameters_are_one_line_errors():
    with pytest.raises(ParameterError, match="modal_skyhook.heave_n_s_pr_m"):
        make_vehicle_controller("modal_skyhook", {"modal_skyhook.heave_n_s_pr_m": 1.0})
    with pytest.raises(ParameterError, match="one line"):
        make_vehicle_controller("modal_skyhook", {"vehicle.accelerometer_x_m": [1.4, 0.0, -1.4],
                                                  "vehicle.accelerometer_y_m": [0.0, 0.0, 0.0]})
    with pytest.raises(ParameterError, match="strategy"):
        make_vehicle_controller("sky")
    with pytest.raises(ParameterError, match="corner_strategy"):
        make_vehicle_controller("corner", {"corner_strategy": "nope"})


def _bits(a: np.ndarray) -> np.ndarray:
    """float64 as their bit patterns, every NaN as one pattern (a NaN's payload is no answer)."""
    return np.where(np.isnan(a), math.nan, a).view(np.uint64)


def test_the_recorded_streams_are_all_there():
    assert sorted(p.stem for p in STREAMS.glob("*.npz")) == sorted(STREAM_NAMES)


@pytest.mark.parametrize("name", STREAM_NAMES)
def test_the_compiled_vehicle_laws_answer_the_recorded_streams_bit_for_bit(name):
    """Each segment's controller fed what the Python law read answers what it answered, to the bit, every period.

    The currents, the four modes, each corner's invalid-input count and modal Skyhook's three
    velocity estimates, through NaN, +-inf, out-of-range and missing stretches (each signal
    in turn, the accelerometers included) and the fail-safe. Every controller reads its
    signals out of the stream's column order (bind), ``swap``'s three laws out of their union.
    """
    data = np.load(STREAMS / f"{name}.npz")
    signals, configs = json.loads(str(data["signals"])), json.loads(str(data["configs"]))
    x, recorded = data["x"], data["out"]
    bounds = [*data["segments"].tolist(), len(x)]
    got = np.empty_like(recorded)
    for config, first, end in zip(configs, bounds, bounds[1:]):
        c = make_vehicle_controller(config["strategy"], config["params"], config["control_period_s"])
        step = c.bind(signals)
        for k in range(first, end):
            currents = step(x[k])
            modal = c.modal_velocities if config["strategy"] == "modal_skyhook" else [math.nan] * 3
            got[k] = [*currents, *c.last_modes, *c.invalid_input_counts, *modal]
    for what, cols in (("currents", slice(0, 4)), ("modes", slice(4, 8)), ("invalid counts", slice(8, 12)),
                       ("modal velocities", slice(12, 15))):
        differs = np.flatnonzero(np.any(_bits(got[:, cols]) != _bits(recorded[:, cols]), axis=1))
        assert differs.size == 0, f"{name}: {what} differ from step {differs[:1].tolist()} on ({differs.size} steps)"
    modes = recorded[:, 4:8]
    if name != "passive":       # passive reads nothing: no fault reaches it
        assert 500 < np.count_nonzero(modes == MODE_FAILSAFE) < 0.1 * modes.size      # faults, and law between them
        assert np.count_nonzero((modes == MODE_HARD) | (modes == MODE_CONTINUOUS)) > 0.1 * modes.size
    if name.startswith("modal"):   # the integrators hold through accelerometer faults (every corner fails safe)
        v, held = recorded[:, 12:15], np.flatnonzero(np.all(modes[1:] == MODE_FAILSAFE, axis=1)) + 1
        assert np.all(np.isfinite(v)) and held.size > 100 and np.array_equal(v[held], v[held - 1])
        assert np.count_nonzero(np.all(v[1:] != v[:-1], axis=1)) > 0.6 * len(v)     # they move between faults


def test_the_vehicle_law_takes_its_signals_from_any_column_order_and_a_read_only_vector():
    """bind(names) reads each signal by name (a state message's float block is read-only): the same answers."""
    rng = np.random.default_rng(11)
    rows = rng.normal(scale=0.5, size=(300, len(VEHICLE_SIGNALS)))
    order = rng.permutation(len(VEHICLE_SIGNALS))
    names = ["fl_x_m", *(VEHICLE_SIGNALS[i] for i in order)]            # and one it does not read
    a = make_vehicle_controller("modal_skyhook", {"modal_skyhook.feedforward_gain": 0.5}, DT)
    b = make_vehicle_controller("modal_skyhook", {"modal_skyhook.feedforward_gain": 0.5}, DT)
    step_a, step_b = a.bind(VEHICLE_SIGNALS), b.bind(names)
    worked = 0
    for row in rows:
        shuffled = np.concatenate(([7.0], row[order]))
        shuffled.flags.writeable = False
        currents = step_a(row)
        assert _bits(currents).tolist() == _bits(step_b(shuffled)).tolist()
        assert a.last_modes.tolist() == b.last_modes.tolist()
        worked += int(np.count_nonzero(currents > 0.0))
    assert a.modal_velocities == b.modal_velocities and worked > 100
