"""Passive damper families in studies, the duplicate-collapse rule and per-plant controller design."""
from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from suspension_common.params import ParameterError, config_path, load_params_file, unflatten
from suspension_sim.analysis.equivalent_damping import equivalent_damping_ratio
from suspension_sim.analysis.metrics import compute_metrics
from suspension_sim.analysis.scenario_matrix import metric_references
from suspension_sim.plant.dampers import damper_from_params
from suspension_sim.plant.presets import plant_from_params
from suspension_sim.runner import run_offline
from suspension_sim.study import load_study, run_study
from suspension_sim.study.cli import main as study_main
from suspension_sim.study.design import StressSpec, expand, load_controllers, load_plants, load_roads
from suspension_sim.study.runs import batchable
from suspension_sim.stress.component import load_component
from suspension_sim.stress.corners import SUMMARY_COLUMNS
from suspension_sim.stress.postprocess import analyse
from suspension_ctrl.registry import controller_from_preset
from test_study import _write_study

SPRING_N_PER_M, SPRUNG_KG = 43200.0, 415.0          # config/presets/sedan_mr.yaml
MASS_SCALES = (1.0, 1.2)
VALVED_PRESET = "sedan_valved"
FAMILY_STUDY = f"""
name: families
controllers:
  presets: [passive, skyhook]
  passive_currents_a: [0.0, 1.25]
  passive_families:
    linear: {{zeta: [0.15, 0.6], rebound_to_compression: 1.0}}
    valved: {{damper: {VALVED_PRESET}, force_scale: [0.5, 2.0]}}
plants:
  presets: [sedan_mr]
  scale: {{sprung_mass_kg: [{MASS_SCALES[0]}, {MASS_SCALES[1]}]}}
roads:
  scenarios: [mr_test1_bump]
  iso8608: {{classes: [C], speeds_kph: [60.0], seeds: 1, duration_s: 2.0}}
"""
#: The mr_current rows of FAMILY_STUDY as the smoke study gave them before passive families existed
#: (commit 806e2e8): (a_w_rms_mps2, tire_load_rms_ratio, stroke_usage).
MR_ROWS_BEFORE = {
    ("passive 0 A", "sedan_mr (sprung_mass_kg x1)", "mr_test1_bump"):
        (0.553409032214846, 0.0944045403272644, 0.4081088059126736),
    ("passive 1.25 A", "sedan_mr (sprung_mass_kg x1)", "mr_test1_bump"):
        (0.7937714938031963, 0.11547211074436188, 0.21332853364870763),
    ("passive 0 A", "sedan_mr (sprung_mass_kg x1)", "iso_C_60kph_s1"):
        (1.4937979404170418, 0.1846235831241649, 0.3668242094097666),
    ("passive 1.25 A", "sedan_mr (sprung_mass_kg x1)", "iso_C_60kph_s1"):
        (1.9809820659456667, 0.2213075577050339, 0.23467945355186043),
    ("passive 0 A", "sedan_mr (sprung_mass_kg x1.2)", "mr_test1_bump"):
        (0.5155163609551195, 0.09223994667424261, 0.47414139284012263),
    ("passive 1.25 A", "sedan_mr (sprung_mass_kg x1.2)", "mr_test1_bump"):
        (0.6748547205989704, 0.1060294891638121, 0.24482446022713722),
    ("passive 0 A", "sedan_mr (sprung_mass_kg x1.2)", "iso_C_60kph_s1"):
        (1.23300516820148, 0.15658652993449407, 0.38971348778339826),
    ("passive 1.25 A", "sedan_mr (sprung_mass_kg x1.2)", "iso_C_60kph_s1"):
        (1.607896017642372, 0.184303449487933, 0.24221123277525305),
}


@pytest.fixture(scope="module")
def family_run(tmp_path_factory):
    """FAMILY_STUDY run in this process: (study, results table, run by key)."""
    tmp = tmp_path_factory.mktemp("families")
    study = load_study(_write_study(tmp / "families.yaml", FAMILY_STUDY))
    table = run_study(study, tmp / "out", "inprocess", report=False, log=lambda s: None)
    return study, table, {run.key: run for run in study.runs}


def _preset_with(scale: float, damper: dict | None = None) -> dict:
    """sedan_mr's parameters, sprung mass scaled, damper replaced: built here, not by the study code."""
    d = dict(load_params_file(config_path("presets", "sedan_mr.yaml")))
    d["sprung_mass_kg"] = SPRUNG_KG * scale
    if damper is not None:
        d["damper"] = damper
    return d


def _offline_row(run, plant_d: dict, command_a: float) -> dict:
    """Metrics, zeta_eq and stress summary of ``run``'s road through run_offline on the plant ``plant_d``."""
    params = plant_from_params(plant_d, "expected")
    traj = run_offline(run.scenario, lambda sample: command_a, params=params)
    row = compute_metrics(traj.columns, **metric_references(params))
    row["zeta_eq"] = equivalent_damping_ratio(traj.columns, params)
    critical = analyse(load_component("lower_a_arm"), traj.columns, "quasi_static").critical   # StressSpec()
    row.update({name: float(getattr(critical, attribute)) for name, attribute in SUMMARY_COLUMNS.items()})
    return row


def _assert_row_equals(row, expected: dict) -> None:
    """Every value of ``expected`` in ``row``, bit for bit (NaN where NaN)."""
    np.testing.assert_array_equal(np.array([row[k] for k in expected], dtype=float),
                                  np.array(list(expected.values()), dtype=float), strict=True)


def _scale_of(run) -> float:
    return dict(run.plant.scales)["sprung_mass_kg"]


def test_linear_family_rows_equal_run_offline_bit_for_bit(family_run):
    study, table, runs = family_run
    rows = table[table["family"] == "linear"]
    assert len(rows) == 2 * len(MASS_SCALES) * len(study.roads)
    for _, row in rows.iterrows():
        run = runs[row["run_key"]]
        assert batchable(run) and row["strategy"] == "constant" and row["passive"]
        zeta = row["family_value"]
        assert row["controller"] == f"linear zeta={zeta:g}"
        damper = dict(run.controller.damper)
        # c lever^2 / (2 sqrt(k m_s)) = zeta on this variant (vertical strut, motion ratio 1: lever 1)
        c = zeta * 2.0 * math.sqrt(SPRING_N_PER_M * SPRUNG_KG * _scale_of(run))
        assert damper["type"] == "linear"
        assert damper["rebound_n_s_per_m"] == pytest.approx(c, rel=1e-12)
        assert damper["compression_n_s_per_m"] == pytest.approx(c, rel=1e-12)
        expected = _offline_row(run, _preset_with(_scale_of(run), damper), 0.0)
        _assert_row_equals(row, expected)
        # the energy-equivalent ratio of a linear damper is its own zeta, whatever the road
        assert row["zeta_eq"] == pytest.approx(zeta, rel=1e-9)


def test_linear_family_splits_rebound_and_compression_around_the_zeta_coefficient():
    ctrls = load_controllers({"passive_families": {"linear": {"zeta": [0.4], "rebound_to_compression": 3.0}}},
                             "factorial", 1, 0)
    plants = load_plants({"presets": ["sedan_mr"], "scale": {"sprung_mass_kg": [0.8, 1.5]}}, "factorial", 1, 0)
    for plant, scale in zip(plants, (0.8, 1.5)):
        damper = dict(ctrls[0].for_plant(plant).damper)
        c = 0.4 * 2.0 * math.sqrt(SPRING_N_PER_M * SPRUNG_KG * scale)
        assert damper["rebound_n_s_per_m"] == pytest.approx(3.0 * damper["compression_n_s_per_m"], rel=1e-12)
        assert 0.5 * (damper["rebound_n_s_per_m"] + damper["compression_n_s_per_m"]) == pytest.approx(c, rel=1e-12)


def test_valved_family_scales_every_force_and_equals_run_offline(family_run):
    study, table, runs = family_run
    base = damper_from_params(load_params_file(config_path("presets", f"{VALVED_PRESET}.yaml"))["damper"])
    rows = table[table["family"] == "valved"]
    assert sorted(set(rows["controller"])) == ["valved x0.5", "valved x2"]
    v = np.linspace(-1.5, 1.5, 61)
    for _, row in rows.iterrows():
        run = runs[row["run_key"]]
        assert batchable(run) and row["passive"]
        scale = row["family_value"]
        damper = unflatten(dict(run.controller.damper))
        scaled = damper_from_params(damper)
        for side in ("rebound", "compression"):        # knees unchanged
            assert getattr(scaled, side).knee_mps == getattr(base, side).knee_mps
        # F(v) is linear in the slopes at fixed knees: every force scales
        np.testing.assert_allclose([scaled.force_n(0.0, x) for x in v], [scale * base.force_n(0.0, x) for x in v],
                                   rtol=1e-12, atol=1e-9)
        expected = _offline_row(run, _preset_with(_scale_of(run), damper), 0.0)
        _assert_row_equals(row, expected)


def test_mr_family_rows_are_unchanged_and_equal_run_offline(family_run):
    study, table, runs = family_run
    rows = table[table["family"] == "mr_current"]
    got = {(r["controller"], r["plant"], r["road"]): (r["a_w_rms_mps2"], r["tire_load_rms_ratio"], r["stroke_usage"])
           for _, r in rows.iterrows()}
    assert got == MR_ROWS_BEFORE
    assert (rows["family_value"] == rows["current_a"]).all() and rows["passive"].all()
    for _, row in rows.iterrows():
        run = runs[row["run_key"]]
        # the controller's part of the run key is what it was before the families existed
        assert run.controller.definition() == {"constant_current_a": row["current_a"]}
        expected = _offline_row(run, _preset_with(_scale_of(run)), row["current_a"])
        _assert_row_equals(row, expected)


def test_every_row_has_the_family_columns(family_run):
    _, table, _ = family_run
    laws = table[table["family"] == ""]
    assert set(laws["controller"]) == {"skyhook"} and not laws["passive"].any()
    assert laws["family_value"].isna().all()
    assert np.isfinite(table["zeta_eq"]).all() and (table["zeta_eq"] > 0).all()
    assert set(table["family"]) == {"", "mr_current", "linear", "valved"}
    assert (table.loc[table["passive"], "strategy"] == "constant").all()


def test_a_law_that_is_a_constant_current_collapses_into_the_family(family_run, tmp_path):
    copy = tmp_path / "my_skyhook.yaml"                  # the same law under another name
    shutil.copyfile(config_path("controllers", "skyhook.yaml"), copy)
    ctrls = load_controllers({"presets": ["passive", "skyhook", str(copy)],
                              "grids": {"passive": {"passive.current_a": [1.25]}},
                              "passive_currents_a": [0.0, 1.25]}, "factorial", 1, 0)
    assert [c.label for c in ctrls] == ["passive 0 A", "passive 1.25 A", "skyhook", "my_skyhook"]
    assert [c.family for c in ctrls] == ["mr_current", "mr_current", "", ""]
    plants = load_plants({"presets": ["sedan_mr"]}, "factorial", 1, 0)
    roads = load_roads({"scenarios": ["mr_test1_bump"]})
    runs = expand(ctrls, plants, roads, StressSpec())
    assert [r.controller.label for r in runs] == ["passive 0 A", "passive 1.25 A", "skyhook"]
    # in a run study: the passive preset is the 0 A member, once, counted as passive
    _, table, _ = family_run
    assert (table["controller"] == "passive 0 A").sum() == len(MASS_SCALES) * 2
    assert "passive" not in set(table["strategy"])
    # the premise: the passive law gives the numbers of the constant current
    run = runs[0]
    params = run.plant.build()
    law = run_offline(run.scenario, controller_from_preset("passive"), params=params)
    const = run_offline(run.scenario, lambda sample: 0.0, params=params)
    for name, column in const.columns.items():
        np.testing.assert_array_equal(law.columns[name], column, err_msg=name)


def test_ecu_plant_preset_is_the_runs_nominal_plant_preset():
    ctrls = load_controllers({"presets": ["continuous_skyhook"],
                              "grids": {"continuous_skyhook": {"ecu.plant_preset": ["sedan_soft_mr"]}}},
                             "factorial", 1, 0)
    plants = load_plants({"presets": ["sedan_mr", "sedan_soft_mr"], "scale": {"sprung_mass_kg": [1.0, 1.3]}},
                         "factorial", 1, 0)
    runs = expand(ctrls, plants, load_roads({"scenarios": ["mr_test1_bump"]}), StressSpec())
    # on sedan_soft_mr the grid point is the preset as designed for that plant: kept once
    assert len(runs) == 4 * 2 - 2
    for run in runs:
        preset = dict(run.controller.params)["ecu.plant_preset"]
        assert preset == ("sedan_soft_mr" if run.controller.factors else run.plant.preset)
    on_sedan = [run.key for run in runs if run.plant.preset == "sedan_mr"]
    assert len(on_sedan) == 4 and len(set(on_sedan)) == 4       # the key carries the ECU's model


@pytest.mark.slow
def test_feb_bands_derived_per_plant_reproduce_the_shipped_preset(tmp_path):
    """The issue's test: FEB designed on sedan_mr by the study has feb.yaml's soft bands."""
    shipped = [float(v) for v in load_params_file(config_path("controllers", "feb.yaml"))["feb"]["soft_bands_hz"]]
    study = load_study(_write_study(tmp_path / "feb.yaml", """
controllers:
  presets: [feb]
  grids: {feb: {feb.soft_bands_hz: [[1.5, 7.63, 12.58, .inf]]}}
  feb: {derive_for_plant: true}
plants: {presets: [sedan_mr], scale: {sprung_mass_kg: [1.0, 1.4]}}
roads: {scenarios: [mr_test1_bump]}
"""))
    bands = {(r.plant.label, r.controller.label): list(dict(r.controller.params)["feb.soft_bands_hz"])
             for r in study.runs}
    assert len(bands) == 4
    for (plant, label), value in bands.items():
        # the nominal preset's design on every variant (the ECU does not know the scaled mass); a grid level stays
        assert value == (shipped if label == "feb" else [1.5, 7.63, 12.58, math.inf]), (plant, label)
    assert shipped[-1] == math.inf


BAD = {
    "unknown family": ("passive_families: {linar: {zeta: [0.3]}}", "linar"),
    "unknown linear key": ("passive_families: {linear: {zeta: [0.3], ratio: 2.0}}", "ratio"),
    "zeta missing": ("passive_families: {linear: {rebound_to_compression: 2.0}}", "zeta"),
    "negative zeta": ("passive_families: {linear: {zeta: [0.3, -0.1]}}", "zeta"),
    "zeta given as a coefficient": ("passive_families: {linear: {zeta: [0.3, 2500.0]}}", "zeta"),
    "zeta not a number": ("passive_families: {linear: {zeta: [soft]}}", "zeta"),
    "bad ratio": ("passive_families: {linear: {zeta: [0.3], rebound_to_compression: 0.0}}", "rebound_to_compression"),
    "valved preset not valved": ("passive_families: {valved: {damper: sedan_mr, force_scale: [1.0]}}", "valved.damper"),
    "valved preset unknown": ("passive_families: {valved: {damper: sedan_valve, force_scale: [1.0]}}", "sedan_valve"),
    "bad force scale": ("passive_families: {valved: {damper: sedan_valved, force_scale: [0.0]}}", "force_scale"),
    "feb derive not a bool": ("presets: [feb]\n  feb: {derive_for_plant: yes please}", "derive_for_plant"),
    "feb unknown key": ("presets: [feb]\n  feb: {derive: true}", "derive"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_family_section_fails_in_one_line_naming_the_key(case, tmp_path, capsys):
    body, key = BAD[case]
    path = _write_study(tmp_path / "bad.yaml", f"controllers:\n  {body}\nroads: {{scenarios: [mr_test1_bump]}}")
    assert study_main([str(path), "--out", str(tmp_path / "out"), "--scheduler", "inprocess"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("suspension_study: error:") and key in err, err
    with pytest.raises(ParameterError):
        load_study(path)


def test_only_the_passive_families_run_on_a_passive_damper():
    ctrls = load_controllers({"presets": ["skyhook"], "passive_currents_a": [0.0],
                              "passive_families": {"linear": {"zeta": [0.3]}}}, "factorial", 1, 0)
    plants = load_plants({"presets": ["sedan_valved"]}, "factorial", 1, 0)
    runs = expand(ctrls, plants, load_roads({"scenarios": ["mr_test1_bump"]}), StressSpec())
    assert [r.controller.label for r in runs] == ["linear zeta=0.3"]
