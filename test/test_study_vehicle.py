"""Vehicle studies: rows are run_vehicle_offline's metrics, verdicts follow the means, resume and failed rows work.

Truth: each row is recomputed here through the public vehicle API (the road built from its spec,
the controller from its preset, run_vehicle_offline, vehicle_metrics), not through the study code;
the verdicts are checked against the definition (no point of the constant-current polyline at least
as good in both objectives), computed here from the rows' own a_v and worst-corner tire load.
"""
from __future__ import annotations

import textwrap

import numpy as np
import pandas as pd
import pytest

from suspension_common.params import ParameterError
from suspension_ctrl.vehicle.controller import vehicle_controller_from_preset
from suspension_sim.analysis.vehicle_metrics import VEHICLE_METRIC_INFO, vehicle_metrics
from suspension_sim.scenario import load_scenario
from suspension_sim.study.design import load_study
from suspension_sim.study.execution import run_study
from suspension_sim.study.report import vehicle_report_tables
from suspension_sim.vehicle import load_vehicle_preset
from suspension_sim.vehicle.simulation import VEHICLE_FIELDS, VehicleRun, run_vehicle_offline

LAWS = ("vehicle_modal_skyhook", "vehicle_corner_skyhook")
CURRENTS_A = (0.0, 1.25, 2.5)
SEEDS = (1, 2)
TINY = f"""
study:
  ros__parameters:
    name: tiny_vehicle
    vehicles:
      presets: [vehicle_sedan]
      controllers:
        presets: [{', '.join(LAWS)}]
        passive_currents_a: [{', '.join(map(str, CURRENTS_A))}]
      roads:
        iso8608: {{classes: [C], speeds_kph: [60.0], seeds: {len(SEEDS)}, first_seed: {SEEDS[0]}, duration_s: 1.0}}
"""


def _write(tmp_path, text: str, name: str = "study.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    folder = tmp_path_factory.mktemp("vehicle_study")
    path = _write(folder, TINY)
    logs: list[str] = []
    table = run_study(load_study(path), folder / "out", "inprocess", log=logs.append)
    return path, folder / "out", table, logs


def _reference_metrics(controller: str, seed: int) -> dict[str, float]:
    """The run as a user writes it with the vehicle API alone."""
    car = load_vehicle_preset("vehicle_sedan")
    template = load_scenario("mr_test2_iso_d")
    run = VehicleRun.from_params({"road": {"tracks": "iso8608_coherent", "road": {**template.road, "iso_class": "C"}},
                                  "speed_mps": 60.0 / 3.6, "duration_s": 1.0, "seed": seed,
                                  "control_period_s": template.control_period_s, "substeps": template.substeps}, car)
    if controller.startswith("passive "):
        current_a = float(controller.split()[1])
        command = lambda values: current_a      # noqa: E731
    else:
        command = vehicle_controller_from_preset(controller).bind(VEHICLE_FIELDS)
    return vehicle_metrics(run_vehicle_offline(car, run, command), car)


def test_rows_are_the_offline_vehicle_runs(tiny):
    _, _, table, _ = tiny
    labels = [*LAWS, *(f"passive {c:g} A" for c in CURRENTS_A)]
    assert len(table) == len(SEEDS) * len(labels)
    assert (table["status"] == "ok").all()
    assert set(table["controller"]) == set(labels)
    assert table.loc[table["passive"], "family"].eq("mr_current").all()
    for _, row in table.iterrows():
        expected = _reference_metrics(row["controller"], int(row["road_seed"]))
        assert {m: row[m] for m in VEHICLE_METRIC_INFO} == expected, row["controller"]
        assert row["stroke_usage_worst"] == max(expected[f"{c}_stroke_usage"] for c in ("fl", "fr", "rl", "rr"))


def _beyond(px: float, py: float, cx: np.ndarray, cy: np.ndarray) -> bool:
    """No point of the polyline (dense samples of each segment) is <= (px, py) in both."""
    s = np.linspace(0.0, 1.0, 20001)[:, None]
    x = (cx[:-1] + s * np.diff(cx)).ravel()
    y = (cy[:-1] + s * np.diff(cy)).ravel()
    return not np.any((x <= px) & (y <= py))


def test_verdicts_follow_the_means_against_the_constant_currents(tiny):
    _, _, table, _ = tiny
    standing, paired = vehicle_report_tables(table)
    means = table.groupby("controller")[["a_v_mps2", "tire_load_rms_ratio_worst"]].mean()
    passive = means.loc[[f"passive {c:g} A" for c in CURRENTS_A]]
    cx, cy = passive["a_v_mps2"].to_numpy(), passive["tire_load_rms_ratio_worst"].to_numpy()
    for law in LAWS:
        r = standing.set_index("controller").loc[law]
        px, py = means.loc[law]
        assert (r["a_w_rms_mps2"], r["tire_load_rms_ratio"]) == pytest.approx((px, py), rel=1e-12)
        assert bool(r["beyond_passive_curve"]) == _beyond(px, py, cx, cy)
        assert bool(r["dominates_every_passive"]) == bool(np.all((px <= cx) & (py <= cy) & ((px < cx) | (py < cy))))
        # paired best-passive comparison of a_v: the per-road difference to the constant current of best mean a_v
        best = passive["a_v_mps2"].idxmin()
        row = paired[(paired["controller"] == law) & (paired["reference"] == "best")
                     & (paired["objective"] == "a_w_rms_mps2") & (paired["speed"] == "all")].iloc[0]
        per_road = table.pivot(index="road", columns="controller", values="a_v_mps2")
        assert row["reference_setting"] == best
        assert row["mean_diff"] == pytest.approx((per_road[law] - per_road[best]).mean(), rel=1e-12)


def test_report_lists_vehicle_tradeoff(tiny):
    _, out, _, _ = tiny
    text = (out / "report.md").read_text()
    assert "a_v - envelope at matched worst-corner tire load" in text
    assert (out / "figures" / "tradeoff_vehicle_sedan_iso_c.png").stat().st_size > 0
    assert "Failed runs" not in text


def test_resume_runs_nothing_again_and_gives_the_same_table(tiny):
    path, out, table, _ = tiny
    logs: list[str] = []
    again = run_study(load_study(path), out, "inprocess", report=False, log=logs.append)
    assert any(f"{len(table)} finished runs" in line for line in logs)
    pd.testing.assert_frame_equal(again, table, check_exact=True)


def test_local_cluster_gives_the_in_process_rows(tiny, tmp_path):
    path, _, table, _ = tiny
    on_dask = run_study(load_study(path), tmp_path, "local", workers=2, report=False, log=lambda s: None)
    pd.testing.assert_frame_equal(on_dask, table, check_exact=True)


def test_run_keys_are_the_definitions(tmp_path):
    one = load_study(_write(tmp_path, TINY, "a.yaml"))
    # same definitions under another study name and order of currents: the same keys
    other = TINY.replace("tiny_vehicle", "other").replace(", ".join(map(str, CURRENTS_A)),
                                                          ", ".join(map(str, CURRENTS_A[::-1])))
    two = load_study(_write(tmp_path, other, "b.yaml"))
    assert {r.key for r in one.runs} == {r.key for r in two.runs}
    assert len({r.key for r in one.runs}) == one.n_runs == 10


def test_a_run_gone_non_finite_is_a_failed_row(tmp_path):
    # RK4 at h = 50 ms: 2 pi f_hop h ~ 2.9 > 2.8, the wheel hop diverges (within 5 s at 0 A)
    text = TINY.replace("duration_s: 1.0}", "duration_s: 5.0, control_period_s: 0.05, substeps: 1}")
    table = run_study(load_study(_write(tmp_path, text)), tmp_path / "out", "inprocess", log=lambda s: None)
    failed = table[table["status"] == "failed"]
    assert len(table) == 10 and "passive 0 A" in set(failed["controller"])
    assert failed["error"].str.contains("plant state went non-finite").all()
    assert failed["a_v_mps2"].isna().all() and (table.loc[table["status"] == "ok", "error"] == "").all()
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Failed runs" in report and f"{len(failed)} of 10 runs stopped" in report


@pytest.mark.parametrize("edit, key", [
    (("presets: [vehicle_sedan]", "presets: [vehicle_sedan]\n      scale: {mass_kg: [1.1]}"), "scale"),
    (("passive_currents_a: [", "passive_currents_a: [-1.0, "), "passive_currents_a"),
    (("classes: [C]", "classes: [Q]"), "classes"),
    (("    vehicles:", "    plants: {presets: [sedan_mr]}\n    vehicles:"), "plants"),
])
def test_bad_vehicle_section_is_one_line_naming_the_key(tmp_path, edit, key):
    with pytest.raises(ParameterError) as exc:
        load_study(_write(tmp_path, TINY.replace(*edit)))
    assert key in str(exc.value) and "\n" not in str(exc.value)
