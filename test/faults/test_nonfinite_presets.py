"""Issue 29 item 5 (a): values no vehicle has (1e308 in a preset or a road) are refused when loaded.

Each refusal is one line naming the file and line, the key, the value and the allowed range;
every shipped preset, scenario and study still loads.
"""
import math

import pytest
import yaml

from suspension_common.params import ParameterError, config_names, config_path
from suspension_sim.plant.presets import list_plant_presets, load_plant_preset
from suspension_sim.plant_factory import make_simulation
from suspension_sim.scenario import list_scenarios, load_scenario
from suspension_sim.study.design import load_study

HUGE = 1e308


def _write_preset(tmp_path, path, value, base="sedan_mr"):
    doc = yaml.safe_load(config_path("presets", f"{base}.yaml").read_text())
    node = doc["/**"]["ros__parameters"]
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    out = tmp_path / f"{base}_bad.yaml"
    out.write_text(yaml.safe_dump(doc))
    return out


def _refusal(load, path) -> str:
    """The one-line error of loading ``path``, which names the file and the line."""
    with pytest.raises(ParameterError) as err:
        load(path)
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{path}:")
    return message


@pytest.mark.parametrize("path, name, allowed", [
    (("spring", "rate_n_per_m"), "spring.rate_n_per_m", "[100.0, 10000000.0]"),
    (("tire", "rate_n_per_m"), "tire.rate_n_per_m", "[10000.0, 10000000.0]"),
    (("damper", "extension", "c0"), "damper.extension.c0", "[0.0, 1000000.0]"),
    (("damper", "compression", "fc"), "damper.compression.fc", "[0.0, 100000.0]"),
    (("end_stops", "rate_n_per_m"), "end_stops.rate_n_per_m", "[0.0, 100000000.0]"),
    (("sprung_mass_kg",), "sprung_mass_kg", "[1.0, 100000.0]"),
    (("damper", "current_max_a"), "damper.current_max_a", "[0.0, 100.0]"),
])
def test_a_preset_value_of_1e308_is_refused_naming_key_value_and_range(tmp_path, path, name, allowed):
    message = _refusal(load_plant_preset, _write_preset(tmp_path, path, HUGE))
    assert f"{name} = 1e+308" in message and f"allowed is {allowed}" in message


def test_valved_and_strut_side_values_are_bounded_too(tmp_path):
    preset = _write_preset(tmp_path, ("damper", "rebound", "high_speed_n_s_per_m"), HUGE, base="sedan_valved")
    with pytest.raises(ParameterError, match=r"damper\.rebound\.high_speed_n_s_per_m = 1e\+308 N s/m is out of range"):
        load_plant_preset(preset)
    # the FE corner's stops go through the same checks
    preset = _write_preset(tmp_path, ("end_stops", "rate_n_per_m"), HUGE, base="wishbone_fe")
    with pytest.raises(ParameterError, match=r"end_stops\.rate_n_per_m = 1e\+308"):
        load_plant_preset(preset)


def _scenario_file(tmp_path, **road):
    doc = yaml.safe_load(config_path("scenarios", "mr_test2_iso_d.yaml").read_text())
    section = next(iter(doc))
    doc[section]["ros__parameters"]["road"].update(road)
    out = tmp_path / "iso_bad.yaml"
    out.write_text(yaml.safe_dump(doc))
    return out


@pytest.mark.parametrize("key, allowed", [("n_max_cpm", "[0.001, 100.0]"), ("grid_step_m", "[0.0001, 500.0]"),
                                          ("fade_in_m", "[0.0, 10000000.0]")])
def test_a_road_value_of_1e308_is_refused_at_load(tmp_path, key, allowed):
    message = _refusal(load_scenario, _scenario_file(tmp_path, **{key: HUGE}))
    assert f"road.{key} = 1e+308" in message and f"allowed is {allowed}" in message


def test_the_iso_grid_must_resolve_the_shortest_wavelength(tmp_path):
    # 1 / (2 n_max) at the shipped band's 2.83 cycles/m: 0.17668 m (by hand)
    nyquist_m = 1.0 / (2.0 * 2.83)
    assert math.isclose(nyquist_m, 0.176678, rel_tol=1e-5)
    make_simulation(load_scenario(_scenario_file(tmp_path, grid_step_m=0.17)))
    with pytest.raises(ParameterError) as err:
        make_simulation(load_scenario(_scenario_file(tmp_path, grid_step_m=0.18)))
    assert "road.grid_step_m = 0.18" in str(err.value) and "0.176678 m" in str(err.value)


def test_every_shipped_preset_scenario_and_study_still_loads():
    presets = list_plant_presets()
    assert {"sedan_mr", "sweeper", "wishbone", "wishbone_fe"} <= set(presets)
    for name in presets:
        load_plant_preset(name)
    for name in list_scenarios():
        make_simulation(load_scenario(name))
    studies = config_names("studies")
    assert {"smoke", "mr_tradeoff", "soft_mr_tradeoff"} <= set(studies)
    for name in studies:
        assert load_study(name).n_runs > 0    # it builds every scaled plant variant and road
