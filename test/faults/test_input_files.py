"""Fault class: every input file fails in one line. Params, scenario, matrix files and road
CSVs with syntax errors, wrong structure, non-UTF-8 bytes, text or other separators give
one ParameterError line naming the file, the line where the parser knows it and what is
allowed; the tools exit 2 without a traceback. Plus a hypothesis fuzz over params files.
"""
from __future__ import annotations

import string

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from suspension_sim.analysis import cli
from suspension_common.params import ParameterError, ParamSpec, load_params_file, validate_all
from suspension_sim.road import MeasuredProfile
from suspension_sim.scenario import Scenario, load_scenario

def write(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


def one_line_error(action) -> str:
    with pytest.raises(ParameterError) as err:
        action()
    text = str(err.value)
    assert "\n" not in text, text
    return text


LOADERS = {"params": lambda path: load_params_file(path, node="simulator"), "road": MeasuredProfile}
FAULTS = [  # (loader, file body, what the one line must say besides the file name)
    ("params", b"simulator:\n  ros__parameters:\n    duration_s: [1, 2\n",
     ":4:1: YAML syntax error: expected ',' or ']'"),
    ("params", b"simulator:\n  ros__parameters:\n\tplant: x\n",
     ":3:1: YAML syntax error: found character '\\t'"),
    ("params", b"simulator:\n  ros__parameters:\n    name: \"\xe9t\xe9\"\n", ":3: byte 0xe9 is not UTF-8 text"),
    ("params", b"x: \x00\n", ":1: character 0 is not allowed in YAML"),
    ("params", b"a: 1\n---\nb: 2\n", ":2:1: YAML syntax error: but found another document"),
    ("params", b"- simulator\n- ros__parameters\n", ":1: the top level is a list"),
    ("params", b"# nothing\n", ": the file is empty"),
    ("params", b"simulator:\n  parameters:\n    plant: x\n",
     ":1: section 'simulator' has no 'ros__parameters' mapping"),
    ("params", b"simulator:\n  ros__parameters:\n    - 1\n", ":3: 'ros__parameters' of 'simulator' is a list"),
    ("params", b"simulator:\n  ros__parameters:\n    plant: x\n    7: 2\n", ":4: parameter name 7 is not allowed"),
    ("params", b"simualtor:\n  ros__parameters:\n    plant: x\n",
     "section 'simualtor' is close: did you mean 'simulator'?"),
    ("params", b"simulator:\n  ros__parameters:\n    seed: 1\n    plant: x\n    seed: 2\n",
     ":5: 'seed' is given twice (first on line 3)"),
    ("params", b"simulator:\n  ros__parameters: {a: !!python/object/apply:os.system [ls]}\n",
     "could not determine a constructor"),
    ("road", b"distance_m;height_m\n0;0\n1;0.01\n", ":1: semicolon separator found"),
    ("road", b"0\t0\n1\t0.01\n", ":1: tab separator found"),
    ("road", b"0,0\n1,abc\n", ":2: 'abc' is not a number"),
    ("road", b"0,0\n\xff,1\n", ":2: byte 0xff is not UTF-8 text"),
    ("road", b"0,0\n1\n", ":2: 1 field(s) in '1'; at least 2"),
    ("road", b"0,0,1\n1,0\n", ":2: 2 fields where the rows above have 3"),
    ("road", b"distance_m,height_m\n", "has 0 data row(s)"),
    ("road", b"0,0\n1,25\n",
     "height 25.0 m at distance 1.0 m (data row 2) is beyond the physical bound of a road profile: |height| <= 0.5 m"),
    ("road", b"0,0\n1,-0.6\n", "height -0.6 m"),
]


@pytest.mark.parametrize("loader, body, expected", FAULTS, ids=[f"{f[0]}{i}" for i, f in enumerate(FAULTS)])
def test_input_file_faults_are_one_line_with_file_line_and_what_is_allowed(tmp_path, loader, body, expected):
    path = write(tmp_path, "input.csv" if loader == "road" else "input.yaml", body)
    text = one_line_error(lambda: LOADERS[loader](path))
    assert str(path) in text and expected in text, text
    assert any(word in text for word in ("required", "allowed", "did you mean")), text  # says what is allowed


def test_scenario_values_are_located_and_misspellings_suggest_the_known_name(tmp_path):
    typo = write(tmp_path, "typo.yaml", "simulator:\n  ros__parameters:\n    plant: sedan_mr\n    duraton_s: 1.0\n")
    text = one_line_error(lambda: load_scenario(typo))
    assert text.startswith(f"{typo}:4: unknown parameter 'duraton_s' (did you mean 'duration_s'")
    nested = write(tmp_path, "road.yaml", "simulator:\n  ros__parameters:\n    road:\n      type: flat\n"
                                          "      heigth_m: 0.1\n")
    assert one_line_error(lambda: load_scenario(nested)).startswith(f"{nested}:5: unknown parameter 'road.heigth_m' "
                                                                     "(did you mean 'road.height_m'")
    bad_value = write(tmp_path, "value.yaml", "simulator:\n  ros__parameters:\n    plant: sedan_mr\n\n"
                                              "    duration_s: -1.0\n")
    assert one_line_error(lambda: load_scenario(bad_value)).startswith(
        f"{bad_value}:5: duration_s = -1.0 s is out of range")
    boolean = write(tmp_path, "bool.yaml", "simulator:\n  ros__parameters:\n    duration_s: true\n")
    assert "duration_s = True is not a number" in one_line_error(lambda: load_scenario(boolean))


def test_an_integer_is_accepted_where_a_double_is_declared(tmp_path):
    path = write(tmp_path, "int.yaml", "simulator:\n  ros__parameters:\n    plant: sedan_mr\n    duration_s: 2\n"
                                       "    speed_mps: 10\n")
    sc = load_scenario(path)
    assert sc.duration_s == 2.0 and type(sc.duration_s) is float and type(sc.speed_mps) is float
    spec = ParamSpec("x_m", 0.5, "a length", min=0.0, max=10.0)
    assert type(spec.validate(3)) is float and type(spec.with_default(3).default) is float


def test_matrix_file_faults_exit_2_in_one_line(tmp_path, capsys):
    cases = {
        "controllers: feb": ":3: controllers = 'feb' is not allowed; a list of names like [a, b] is required",
        "controllers: [feb]\n    scenarios: [no_such_scenario]": ":4: scenario = 'no_such_scenario' is unknown",
        "controllers: [feb]\n    bump_family: [A]": ":4: bump_family = ['A'] is not allowed",
        "controllers: [feb\n": "YAML syntax error",
    }
    for body, expected in cases.items():
        path = write(tmp_path, "matrix.yaml", f"/**:\n  ros__parameters:\n    {body}\n")
        assert cli.matrix_main(["--matrix", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(path) in err and expected in err, err


def test_a_road_at_the_height_bound_is_accepted(tmp_path):
    path = write(tmp_path, "road.csv", "# profile\ndistance_m,height_m\n0,-0.5\n\n2,0.5  # a kerb\n")
    np.testing.assert_allclose(MeasuredProfile(path).height_m(np.array([0.0, 1.0, 2.0])), [-0.5, 0.0, 0.5])


def test_a_bad_road_csv_named_by_a_scenario_stops_the_matrix_with_exit_2(tmp_path, capsys):
    road = write(tmp_path, "road.csv", "0;0\n1;0.01\n")
    scenario = write(tmp_path, "csv_road.yaml", "simulator:\n  ros__parameters:\n    name: csv_road\n"
                     f"    plant: sedan_mr\n    duration_s: 0.05\n    road:\n      type: csv\n      csv_path: {road}\n")
    assert cli.matrix_main(["--scenarios", str(scenario), "--controllers", "passive", "--out", str(tmp_path / "o"),
                            "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{road}:1: semicolon separator found" in err


# -- fuzz -------------------------------------------------------------------------------
YAMLISH = st.text(alphabet=string.printable + "äé\x00\x85\u2028", max_size=200)
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(allow_nan=True),
                    st.text(max_size=20))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.one_of(st.text(max_size=12), st.integers()),
                                                                       inner, max_size=4)), max_leaves=12)
NAMES = st.sampled_from(["name", "plant", "duration_s", "speed_mps", "speed_profile", "control_period_s", "substeps",
                         "seed", "road", "road.type", "road.height_m", "road.iso_class", "duraton_s", "x"])
SCENARIO_VALUES = st.dictionaries(st.one_of(NAMES, st.text(max_size=12)), VALUES, max_size=6)
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(text=YAMLISH)
def test_fuzz_any_text_as_a_params_file_loads_or_fails_in_one_line(tmp_path, text):
    path = write(tmp_path, "fuzz.yaml", text)
    try:
        values = load_params_file(path, node="simulator")
    except ParameterError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc)
    else:
        assert isinstance(values, dict) and values


@FUZZ
@given(body=st.one_of(VALUES, st.fixed_dictionaries({"simulator": st.fixed_dictionaries(
    {"ros__parameters": st.one_of(SCENARIO_VALUES, VALUES)})})))
def test_fuzz_any_structure_as_a_scenario_file_builds_or_fails_in_one_line(tmp_path, body):
    path = write(tmp_path, "fuzz.yaml", yaml.safe_dump(body, allow_unicode=True))
    try:
        scenario = load_scenario(path)
    except ParameterError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc), str(exc)
    else:
        assert isinstance(scenario, Scenario)


@FUZZ
@given(values=SCENARIO_VALUES)
def test_fuzz_any_values_validate_or_fail_in_one_line(values):
    from suspension_sim.scenario import SCENARIO_PARAMETERS

    try:
        validate_all(SCENARIO_PARAMETERS, values)
    except ParameterError as exc:
        assert "\n" not in str(exc)
