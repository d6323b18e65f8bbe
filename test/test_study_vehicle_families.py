"""Vehicle studies against the passive families at four corners, on scaled vehicles, with stress per corner.

Truth: the decoupled vehicle (CG at mid-wheelbase, m = 4 m_s, one road under every wheel) is
four quarter cars, so a family member at its four corners must give the quarter-car study's
member run; a linear member's coefficient follows c = zeta 2 sqrt(k m) / lever^2 at each
axle's own body load; a scaled vehicle is the vehicle a user writes with the scaled values;
the stress columns are stress/corners.py's analysis of the run recomputed here through the
public API, the worst corner picked here from the four; a current means nothing to a passive
damper, so on passive corners only the linear and valved members run; a run key is what
determines the numbers (the member's dampers, the stress settings), never a label.
"""
from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest
import yaml

from suspension_common.params import ParameterError, config_path, load_params_file
from suspension_sim.analysis.vehicle_metrics import VEHICLE_METRIC_INFO, vehicle_metrics
from suspension_sim.plant import kernel
from suspension_sim.road import FlatRoad, HalfSineBump
from suspension_sim.road.speed import SpeedProfile
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario, load_scenario
from suspension_sim.stress.component import load_component
from suspension_sim.stress.corners import analyse_corners
from suspension_sim.study.design import load_study
from suspension_sim.study.execution import open_executor, run_study
from suspension_sim.study.report import vehicle_report_tables, write_report
from suspension_sim.vehicle import TwoTrackRoad, VehicleRun, load_vehicle_preset, run_vehicle_offline
from suspension_sim.vehicle.ecu_calibration import ecu_calibration
from suspension_sim.vehicle.simulation import VEHICLE_FIELDS
from suspension_ctrl.vehicle.controller import load_vehicle_controller_preset, vehicle_controller_from_preset

CORNERS = ("fl", "fr", "rl", "rr")
ZETAS = (0.25, 0.6)
VALVED_SCALES = (0.7, 1.4)
CURRENT_A = 1.0
FAMILIES = f"""
        passive_currents_a: [{CURRENT_A}]
        passive_families:
          linear: {{zeta: [{', '.join(map(str, ZETAS))}], rebound_to_compression: 2.0}}
          valved: {{damper: sedan_valved, force_scale: [{', '.join(map(str, VALVED_SCALES))}]}}"""
VEHICLE_STUDY = f"""
study:
  ros__parameters:
    name: vehicle_families
    vehicles:
      presets: [vehicle_sedan]
      controllers:{FAMILIES}
      roads:
        iso8608: {{classes: [C], speeds_kph: [60.0], seeds: 1, duration_s: 1.0}}
"""
QUARTER_STUDY = f"""
study:
  ros__parameters:
    name: quarter_families
    plants: {{presets: [sedan_mr]}}
    controllers:{FAMILIES.replace('        ', '      ')}
    roads:
      iso8608: {{classes: [C], speeds_kph: [60.0], seeds: 1, duration_s: 1.0}}
"""


def _write(folder, text: str, name: str = "study.yaml"):
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


class _SameUnderEveryWheel(TwoTrackRoad):
    """One road under all four wheels at once (no wheelbase delay): the decoupled vehicle's input."""

    def corner_heights_m(self, x_m):
        z = self.left.height_m(np.asarray(x_m, dtype=float))
        return np.stack([z, z, z, z])


def test_a_family_member_at_four_corners_of_the_decoupled_vehicle_is_the_quarter_car_member(tmp_path):
    """Bit for bit: the same damper (designed on the same 415 kg corner), the same forces, the same RK4 stages."""
    vehicle_study = load_study(_write(tmp_path, VEHICLE_STUDY, "v.yaml"))
    quarter_study = load_study(_write(tmp_path, QUARTER_STUDY, "q.yaml"))
    variant, plant = vehicle_study.plants[0], quarter_study.plants[0]
    quarter = {c.label: c.for_plant(plant) for c in quarter_study.controllers}
    road = {"type": "half_sine", "height_m": 0.05, "length_m": 3.5, "start_m": 2.0, "count": 2, "gap_m": 5.0}
    scenario = Scenario("t1", "sedan_mr", road, speed_mps=20 / 3.6, duration_s=2.0)
    run = VehicleRun(_SameUnderEveryWheel(HalfSineBump(0.05, 3.5, 2.0, 2, 5.0), FlatRoad(), 2.8),
                     SpeedProfile([0.0], [20 / 3.6]), duration_s=2.0)
    settings = [s.for_vehicle(variant) for s in vehicle_study.controllers]
    assert {s.family for s in settings} == {"mr_current", "linear", "valved"}
    assert {s.label for s in settings} == set(quarter)
    for setting in settings:
        mine = quarter[setting.label]
        if setting.family != "mr_current":      # every corner carries the member's damper, as the quarter car
            assert dict(setting.dampers) == {"front": mine.damper, "rear": mine.damper}, setting.label
        car = variant.with_dampers(setting.dampers).build()
        traj = run_vehicle_offline(car, run, setting.command_function())
        command_a = mine.command_a
        reference = run_offline(scenario, lambda s: command_a, params=plant.with_damper(mine.damper).build())
        assert np.ptp(reference["damper_force_n"]) > 100.0      # the damper really works
        for corner in CORNERS:
            for name in kernel.OUT_FIELDS:
                assert np.array_equal(traj.corner(corner)[name], reference[name]), (setting.label, corner, name)


def test_a_linear_member_is_designed_on_each_axle_at_its_own_body_load(tmp_path):
    """CG forward: c = zeta 2 sqrt(k m_axle) / lever^2 per axle (lever 1 here), rebound / compression as given."""
    d = dict(load_params_file(config_path("vehicles", "vehicle_sedan.yaml")))
    d["body"] = {**d["body"], "cg_to_front_axle_m": 1.18}
    preset = tmp_path / "front_heavy.yaml"
    preset.write_text(yaml.safe_dump({"/**": {"ros__parameters": {**d, "name": "front_heavy"}}}))
    study = load_study(_write(tmp_path, VEHICLE_STUDY.replace("[vehicle_sedan]", f"[{preset}]")))
    member = next(s for s in study.controllers if s.label == f"linear zeta={ZETAS[1]:g}")
    dampers = dict(member.for_vehicle(study.plants[0]).dampers)
    m_front, m_rear = 0.5 * 1660.0 * (2.8 - 1.18) / 2.8, 0.5 * 1660.0 * 1.18 / 2.8
    for axle, mass in (("front", m_front), ("rear", m_rear)):
        damper = dict(dampers[axle])
        mean = 0.5 * (damper["rebound_n_s_per_m"] + damper["compression_n_s_per_m"])
        assert mean == pytest.approx(ZETAS[1] * 2.0 * math.sqrt(43200.0 * mass), rel=1e-12), axle
        assert damper["rebound_n_s_per_m"] == pytest.approx(2.0 * damper["compression_n_s_per_m"], rel=1e-12)
    car = study.plants[0].with_dampers(tuple(dampers.items())).build()
    assert all(c.damper.is_passive for c in car.corners)


SCALES = {"body.mass_kg": 1.2, "body.pitch_inertia_kg_m2": 1.1, "corners.spring.rate_n_per_m": 1.1,
          "corners.rear.tire.rate_n_per_m": 0.9}
SCALED_STUDY = f"""
study:
  ros__parameters:
    name: scaled
    vehicles:
      presets: [vehicle_sedan]
      scale: {{{', '.join(f'{k}: [{v}]' for k, v in SCALES.items())}}}
      controllers:
        presets: [vehicle_modal_skyhook]
        passive_currents_a: [0.5]
        passive_families: {{linear: {{zeta: [0.3]}}}}
      roads:
        iso8608: {{classes: [C], speeds_kph: [60.0], seeds: 1, duration_s: 1.0}}
      stress: {{component: lower_a_arm, mode: quasi_static}}
"""


def _scaled_preset_files(folder, damper: dict | None = None, name: str = "scaled_sedan"):
    """The scaled vehicle written out as a user would: a vehicle preset and two scaled quarter-car corner presets."""
    corner = dict(load_params_file(config_path("presets", "sedan_mr.yaml")))
    if damper is not None:
        corner["damper"] = damper
    for axle, tire in (("front", 1.0), ("rear", SCALES["corners.rear.tire.rate_n_per_m"])):
        c = {**corner, "spring": {**corner["spring"], "rate_n_per_m": 43200.0 * SCALES["corners.spring.rate_n_per_m"]},
             "tire": {**corner["tire"], "rate_n_per_m": 225000.0 * tire}}
        (folder / f"{name}_{axle}.yaml").write_text(yaml.safe_dump({"/**": {"ros__parameters": c}}))
    d = dict(load_params_file(config_path("vehicles", "vehicle_sedan.yaml")))
    d["body"] = {**d["body"], "mass_kg": 1660.0 * SCALES["body.mass_kg"],
                 "pitch_inertia_kg_m2": 3250.0 * SCALES["body.pitch_inertia_kg_m2"]}
    d["corners"] = {axle: str(folder / f"{name}_{axle}.yaml") for axle in ("front", "rear")}
    (folder / f"{name}.yaml").write_text(yaml.safe_dump({"/**": {"ros__parameters": d}}))
    return folder / f"{name}.yaml"


def _reference_run(car, seed: int = 1):
    template = load_scenario("mr_test2_iso_d")
    return VehicleRun.from_params({"road": {"tracks": "iso8608_coherent", "road": {**template.road, "iso_class": "C"}},
                                   "speed_mps": 60.0 / 3.6, "duration_s": 1.0, "seed": seed,
                                   "control_period_s": template.control_period_s, "substeps": template.substeps}, car)


@pytest.fixture(scope="module")
def scaled(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scaled_vehicle")
    table = run_study(load_study(_write(folder, SCALED_STUDY)), folder / "out", "inprocess", log=lambda s: None)
    return folder, table


def test_a_scaled_vehicle_is_the_vehicle_built_from_the_scaled_preset(scaled):
    """Each row is the run on the preset written with the scaled values: bit for bit at the MR corners.

    The linear member is designed on the scaled corner (498 kg, 1.1 x 43.2 N/mm): the reference
    writes c = zeta 2 sqrt(k m) by hand, which may differ from the study's product in the last bit,
    so that row agrees to round-off.
    """
    folder, table = scaled
    car = load_vehicle_preset(_scaled_preset_files(folder))
    assert car.body["mass_kg"] == 1660.0 * 1.2 and car.corners[3].tire.rate_n_per_m == 225000.0 * 0.9
    assert car.corner_sprung_masses_kg().tolist() == [0.25 * 1660.0 * 1.2] * 4
    c = 0.3 * 2.0 * math.sqrt(43200.0 * 1.1 * 0.25 * 1660.0 * 1.2)
    linear = load_vehicle_preset(_scaled_preset_files(folder, {"type": "linear", "rebound_n_s_per_m": c,
                                                               "compression_n_s_per_m": c}, "scaled_linear"))
    assert (table["status"] == "ok").all() and len(table) == 3
    for key, factor in SCALES.items():
        assert (table[f"scale.{key}"] == factor).all()
    assert table["plant"].str.startswith("vehicle_sedan (body.mass_kg x1.2").all()
    commands = {"vehicle_modal_skyhook": vehicle_controller_from_preset("vehicle_modal_skyhook").bind(VEHICLE_FIELDS),
                "passive 0.5 A": lambda values: 0.5, "linear zeta=0.3": lambda values: 0.0}
    for _, row in table.iterrows():
        vehicle = linear if row["family"] == "linear" else car
        expected = vehicle_metrics(run_vehicle_offline(vehicle, _reference_run(vehicle), commands[row["controller"]]),
                                   vehicle)
        got = {m: row[m] for m in VEHICLE_METRIC_INFO}
        if row["family"] == "linear":
            assert got == pytest.approx(expected, rel=1e-9, abs=1e-15)
        else:
            assert got == expected, row["controller"]


def test_stress_rows_are_the_corner_analysis_of_the_same_run(scaled):
    """Per corner: stress/corners.py on the recomputed run; worst: the lowest safety factor, the highest others."""
    folder, table = scaled
    car = load_vehicle_preset(_scaled_preset_files(folder))
    row = table[table["controller"] == "passive 0.5 A"].iloc[0]
    traj = run_vehicle_offline(car, _reference_run(car), lambda values: 0.5)
    results = analyse_corners(load_component("lower_a_arm"), traj, car, "quasi_static")
    critical = {c: results[c].critical for c in CORNERS}
    attributes = {"peak_von_mises_pa": "peak_von_mises_pa", "safety_factor_yield": "safety_factor_yield",
                  "dynamic_load_factor": "dynamic_load_factor", "fatigue_damage_per_event": "damage"}
    for column, attribute in attributes.items():
        for c in CORNERS:
            assert row[f"{c}_{column}"] == getattr(critical[c], attribute), (c, column)
    assert row["safety_factor_yield"] == min(p.safety_factor_yield for p in critical.values())
    worst = min(CORNERS, key=lambda c: critical[c].safety_factor_yield)
    assert row["stress_worst_corner"] == worst
    for column in ("peak_von_mises_pa", "dynamic_load_factor"):
        assert row[column] == max(getattr(p, column) for p in critical.values())
    assert row["fatigue_damage_per_event"] == max(p.damage for p in critical.values()) > 0.0
    # 1 s at 60 km/h is 17 m: an event, no damage per km at any corner
    assert math.isnan(row["fatigue_damage_per_km"]) and row["stress_component"] == "lower_a_arm"
    assert len({row[f"{c}_safety_factor_yield"] for c in CORNERS}) == 4       # each corner its own loads
    assert row["a_s_peak_mps2"] == max(np.max(np.abs(traj[f"{c}_a_s_mps2"])) for c in CORNERS)


def test_verdicts_are_against_every_family_and_stress_is_in_the_standing(scaled):
    _, table = scaled
    standing, _ = vehicle_report_tables(table)
    passive = standing[standing["passive"]]
    assert set(passive["family"]) == {"mr_current", "linear"}
    law = standing[~standing["passive"]].iloc[0]
    rows = table[table["controller"] == law["controller"]]
    assert law["safety_factor_yield"] == rows["safety_factor_yield"].mean()
    assert not math.isnan(law["a_s_peak_mps2"])


@pytest.mark.parametrize("edit, key", [
    (("corners.rear.tire.rate_n_per_m: [0.9]", "corners.rear.tire.nope: [0.9]"), "corners.rear.tire.nope"),
    (("body.mass_kg: [1.2]", "body.mass_kg: [-1.2]"), "scale.body.mass_kg"),
    (("body.mass_kg: [1.2]", "body.mass_kg: [1e-9]"), "mass_kg"),
    (("zeta: [0.3]", "zeta: [-0.3]"), "passive_families.linear.zeta"),
    (("mode: quasi_static", "mode: static"), "stress.mode"),
    (("component: lower_a_arm", "component: no_such_part"), "stress.component"),
])
def test_bad_scale_family_or_stress_is_one_line_naming_the_key(tmp_path, edit, key):
    with pytest.raises(ParameterError) as exc:
        load_study(_write(tmp_path, SCALED_STUDY.replace(*edit)))
    assert key in str(exc.value) and "\n" not in str(exc.value)


def test_the_report_reads_the_families_and_the_worst_corner_stress(scaled):
    """The vehicle report names its passive families and has the quarter car's fatigue section and columns."""
    folder, table = scaled
    text = (folder / "out" / "report.md").read_text()
    assert "Passive families at all four corners: mr_current, linear." in text
    header = next(line for line in text.splitlines() if line.startswith("| setting | family | value |"))
    assert "a_v [m/s^2]" in header and "damage/km" in header and "damage/event" in header
    assert "linear zeta=0.3 | linear | 0.3 |" in text
    assert "## Fatigue" in text and (folder / "out" / "figures" / "fatigue_damage_per_km.png").stat().st_size > 0


def _all_linear_study(folder, controllers: str):
    """A vehicle whose four corners are sedan_linear (passive dampers) under ``controllers``."""
    d = dict(load_params_file(config_path("vehicles", "vehicle_sedan.yaml")))
    d["corners"] = {"front": "sedan_linear", "rear": "sedan_linear"}
    preset = folder / "linear_sedan.yaml"
    preset.write_text(yaml.safe_dump({"/**": {"ros__parameters": {**d, "name": "linear_sedan"}}}))
    return _write(folder, VEHICLE_STUDY.replace("[vehicle_sedan]", f"[{preset}]").replace(FAMILIES, controllers))


def test_on_passive_corners_only_the_linear_and_valved_families_run(tmp_path):
    """A current means nothing to a passive damper (as on a quarter car): they drop, or the file is refused."""
    with pytest.raises(ParameterError) as exc:
        load_study(_all_linear_study(tmp_path, "\n        passive_currents_a: [0.0, 1.0]"))
    assert "no controller setting runs on the vehicles" in str(exc.value) and "\n" not in str(exc.value)
    study = load_study(_all_linear_study(tmp_path, FAMILIES))
    assert [r.controller.family for r in study.runs] == ["linear"] * len(ZETAS) + ["valved"] * len(VALVED_SCALES)


def test_run_keys_are_the_members_dampers_and_the_stress_settings(tmp_path):
    """Every member its own run (its damper defines it); another stress mode, other runs; same file, same keys."""
    study = load_study(_write(tmp_path, VEHICLE_STUDY, "a.yaml"))
    keys = [r.key for r in study.runs]
    assert len(set(keys)) == len(keys) == 1 + len(ZETAS) + len(VALVED_SCALES)
    again = load_study(_write(tmp_path, VEHICLE_STUDY.replace("vehicle_families", "renamed"), "b.yaml"))
    assert [r.key for r in again.runs] == keys
    transient = VEHICLE_STUDY.rstrip() + "\n      stress: {mode: transient}\n"
    assert not set(keys) & {r.key for r in load_study(_write(tmp_path, transient, "c.yaml")).runs}


def test_modal_skyhook_runs_on_an_ecu_calibrated_for_the_car_unless_the_study_varies_it(tmp_path):
    """The ECU's car is the vehicle preset it runs on; a scaled value and a varied one are not told to it.

    A sedan with the CG forward and higher and other bars. Truth: the accelerometers at the
    FL, FR, RL strut tops (x = a, a, a - L; y = +-t/2), the preset's body values, and the roll
    share of the axles' suspension and tires in series (docs/vehicle.md, "Equations"). As the
    quarter car's ECU model (the nominal preset), a scaled mass is not known to the ECU.
    """
    from suspension_sim.study.vehicle import load_vehicle_controllers, load_vehicle_variants
    d = yaml.safe_load(config_path("vehicles", "vehicle_sedan.yaml").read_text())
    d["/**"]["ros__parameters"]["body"].update(cg_to_front_axle_m=1.18, cg_height_m=0.66)
    d["/**"]["ros__parameters"]["anti_roll_bars"] = {"front_n_per_m": 15000.0, "rear_n_per_m": 2000.0}
    (tmp_path / "forward.yaml").write_text(yaml.safe_dump(d))
    car, = load_vehicle_variants({"presets": [str(tmp_path / "forward.yaml")], "scale": {"body.mass_kg": [1.2]}}, "t")
    law, = (s for s in load_vehicle_controllers({"presets": ["vehicle_modal_skyhook"]}, "t") if not s.is_constant)
    ecu = dict(law.for_vehicle(car).params)
    assert ecu["vehicle.accelerometer_x_m"] == pytest.approx((1.18, 1.18, 1.18 - 2.8), rel=1e-15)
    assert ecu["vehicle.accelerometer_y_m"] == (0.775, -0.775, 0.775)
    assert (ecu["vehicle.cg_height_m"], ecu["vehicle.cg_to_front_axle_m"], ecu["vehicle.body_mass_kg"]) == \
        (0.66, 1.18, 1660.0)
    k_w, k_t, t2 = 43200.0, 225000.0, 1.55 ** 2             # sedan_mr: wheel rate, tire rate; both tracks
    front, rear = ((k_w / 2 + bar) * t2 * (k_t * t2 / 2) / ((k_w / 2 + bar) * t2 + k_t * t2 / 2)
                   for bar in (15000.0, 2000.0))
    assert ecu["vehicle.roll_stiffness_front_share"] == pytest.approx(front / (front + rear), rel=1e-12)
    varied, = (s for s in load_vehicle_controllers({"presets": ["vehicle_modal_skyhook"], "grids": {
        "vehicle_modal_skyhook": {"vehicle": {"cg_height_m": [0.5]}}}}, "t") if dict(s.factors))
    mine = dict(varied.for_vehicle(car).params)
    assert mine["vehicle.cg_height_m"] == 0.5 and mine["vehicle.accelerometer_x_m"] == ecu["vehicle.accelerometer_x_m"]
    # a law that reads no geometry is left as it is
    corner, = (s for s in load_vehicle_controllers({"presets": ["vehicle_corner_skyhook"]}, "t") if not s.is_constant)
    assert not {k for k in dict(corner.for_vehicle(car).params) if k.startswith("vehicle.")} - \
        {k for k in dict(corner.params) if k.startswith("vehicle.")}


def test_a_vehicle_law_runs_with_the_corners_preset_as_its_ecu_model(tmp_path):
    """As the quarter car's laws: the ECU's damper model (force -> current) is the plant's corner preset.

    On vehicle_sedan the setting is unchanged (the same run keys as before: the preset is that
    car's calibration); a vehicle with a different preset per axle keeps the law's own (one ECU
    model serves all four corners).
    """
    from suspension_sim.study.vehicle import load_vehicle_controllers, load_vehicle_variants
    law = next(s for s in load_vehicle_controllers({"presets": ["vehicle_modal_skyhook"]}, "t") if not s.is_constant)
    assert dict(law.params)["ecu.plant_preset"] == "sedan_mr"
    soft, = load_vehicle_variants({"presets": ["vehicle_sedan_soft_mr"]}, "t")
    sedan, = load_vehicle_variants({"presets": ["vehicle_sedan"]}, "t")
    assert dict(law.for_vehicle(soft).params)["ecu.plant_preset"] == "sedan_soft_mr"
    assert law.for_vehicle(sedan) == law
    # a law with an ECU model of neither axle's preset keeps it
    own = dataclasses.replace(law, params=tuple(sorted({**dict(law.params),
                                                        "ecu.plant_preset": "sedan_linear"}.items())))
    for axle in ("front", "rear"):      # each axle on sedan_mr once
        mixed = yaml.safe_load(config_path("vehicles", "vehicle_sedan_soft_mr.yaml").read_text())
        mixed["/**"]["ros__parameters"]["corners"][axle] = "sedan_mr"
        (tmp_path / f"{axle}.yaml").write_text(yaml.safe_dump(mixed))
        mixed_variant, = load_vehicle_variants({"presets": [str(tmp_path / f"{axle}.yaml")]}, "t")
        assert own.for_vehicle(mixed_variant) == own, axle


class _CountingExecutor:
    """An executor that draws here and counts the tasks it was handed (the report's figures)."""

    def __init__(self):
        self.tasks = 0

    def map(self, function, items):
        items = list(items)
        self.tasks += len(items)
        return [function(item) for item in items]


def _files(folder) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("scheduler", ["counting", "local"])
def test_the_vehicle_reports_figures_are_drawn_on_the_executor_as_the_quarter_cars(scaled, tmp_path, scheduler):
    """Every figure of the vehicle report is a task of the study's executor, and the files equal those drawn here."""
    folder, table = scaled
    study = load_study(folder / "study.yaml")
    write_report(study, table, tmp_path / "here")
    if scheduler == "counting":
        executor = _CountingExecutor()
        write_report(study, table, tmp_path / "there", executor)
    else:
        with open_executor(scheduler, 1) as executor:
            write_report(study, table, tmp_path / "there", executor)
    here, there = _files(tmp_path / "here"), _files(tmp_path / "there")
    figures = [name for name in here if name.startswith("figures/")]
    assert "figures/fatigue_damage_per_km.png" in figures and any(n.startswith("figures/tradeoff_") for n in figures)
    if scheduler == "counting":
        assert executor.tasks == len(figures)
    assert here.keys() == there.keys()
    assert [name for name in here if here[name] != there[name]] == []


@pytest.mark.parametrize("preset", ["vehicle_modal_skyhook", "vehicle_modal_skyhook_ff"])
def test_the_shipped_modal_presets_carry_the_calibration_of_vehicle_sedan(preset):
    """Every ``vehicle.*`` value of a shipped modal preset is ecu_calibration(vehicle_sedan)'s, exactly.

    So a study of vehicle_sedan runs the preset as written (docs/studies.md), and an edit of the
    car that changes its calibration fails here instead of leaving the presets behind.
    """
    calibration = ecu_calibration(load_vehicle_preset("vehicle_sedan"))
    _, _, params = load_vehicle_controller_preset(preset)
    shipped = {k: (list(v) if isinstance(v, (list, tuple)) else v) for k, v in params.items()
               if k.startswith("vehicle.")}
    assert shipped == calibration
