"""Property-based fuzz test of every controller law (issue 17, Tests): arbitrary valid
parameter values drawn from the law's ParamSpecs (and the sensor ranges), arbitrary floats
(NaN, inf, huge, subnormal, -0.0) in every Measurements field. Properties, per step: no
exception; the current is finite and within [i_min_a, i_max_a]; the mode is a DamperCommand
mode and agrees with the current; fail-safe exactly on the samples that are non-finite or
outside the drawn plausible ranges in a signal the law reads (or a dt_s outside the control
periods), and then the drawn fail-safe current; invalid_input_count counts those samples.
"""
import math

import pytest
import yaml
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from suspension_ctrl.laws.force_tracking import ForceLaw
from suspension_ctrl.measurements import (CONTROL_PERIOD_RANGE_S, MODE_CONTINUOUS, MODE_FAILSAFE, MODE_HARD,
                                          MODE_SOFT, Measurements)
from suspension_ctrl.registry import (STRATEGIES, check_params, controller_from_preset, controller_specs, law_specs,
                                      make_controller)
from suspension_ctrl.sensor_ranges import SPECS as RANGE_SPECS
from suspension_common.params import ParameterError, ParamSpec

DT = 0.001
FIELDS = ("dt_s",) + tuple(f for f in Measurements.__dataclass_fields__ if f != "dt_s")
SPECIAL = (0.0, -0.0, 5e-324, -5e-324, 2.2e-308, 1e-300, 1e300, -1e300, 1.7976931348623157e308, math.nan,
           math.inf, -math.inf)
#: Any float, mostly ordinary motion so that the laws' filters run through real states too.
VALUES = st.one_of(st.floats(-3.0, 3.0), st.floats(), st.sampled_from(SPECIAL), st.floats(-200.0, 200.0))
DT_VALUES = st.one_of(st.just(DT), st.just(DT), st.floats(), st.sampled_from(SPECIAL))


#: Plant presets with an MR damper, the ECU models a force-tracking law accepts.
MR_PRESETS = ("sedan_mr", "wishbone")


def spec_values(spec: ParamSpec):
    """Any value the spec itself accepts."""
    if spec.choices is not None:
        return st.sampled_from(spec.choices)
    if spec.name == "ecu.plant_preset":
        return st.sampled_from(MR_PRESETS)
    if isinstance(spec.default, bool):
        return st.booleans()
    if isinstance(spec.default, int):
        return st.integers(int(spec.min), int(spec.max))
    return st.floats(spec.min, spec.max)


@st.composite
def valid_params(draw, strategy):
    """Every parameter of the law and the sensor ranges, each from its spec, the ones bound
    to each other drawn so that the set is valid (a refusal is then a failure).
    """
    specs = {s.name: s for s in law_specs(strategy) + RANGE_SPECS}
    values = {name: draw(spec_values(s)) for name, s in specs.items() if not isinstance(s.default, list)}
    i_min = draw(st.floats(0.0, 10.0, exclude_max=True))
    i_max = draw(st.floats(i_min, 10.0, exclude_min=True))
    values.update({"i_min_a": i_min, "i_max_a": i_max, "failsafe_current_a": draw(st.floats(i_min, i_max))})
    if strategy == "passive":
        values["passive.current_a"] = draw(st.floats(i_min, i_max))
    if strategy == "feb":
        edges = sorted(set(draw(st.lists(st.floats(0.0, 1e3), min_size=2, max_size=8))))
        edges = edges[:len(edges) // 2 * 2] or [0.0, 1.0]
        if draw(st.booleans()):
            edges[-1] = math.inf
        low = draw(st.floats(specs["feb.bandpass_low_hz"].min, specs["feb.bandpass_low_hz"].max))
        high = draw(st.floats(max(low, specs["feb.bandpass_high_hz"].min), 0.5 / DT, exclude_min=True,
                              exclude_max=True))
        half_rate_hz = (1.0 / DT) / 2   # as SciPy scales the edges: a designable band stays apart there
        assume(low / half_rate_hz < high / half_rate_hz)
        values.update({"feb.soft_bands_hz": edges, "feb.bandpass_low_hz": low, "feb.bandpass_high_hz": high})
    for name in [n for n in values if n.startswith("sensor_range.") and n.endswith(".min")]:
        limit = specs[name].max
        values[name] = -draw(st.floats(0.0, limit))
        values[name[:-3] + "max"] = draw(st.floats(0.0, limit, exclude_min=values[name] == 0.0))
    return values


def invalid(sample: dict, params: dict, uses) -> bool:
    """The truth the guard must follow, from the drawn values: any signal read non-finite or
    outside its range, or a dt_s outside the control periods.
    """
    lo, hi = CONTROL_PERIOD_RANGE_S
    if not (math.isfinite(sample["dt_s"]) and lo <= sample["dt_s"] <= hi):
        return True
    return any(not math.isfinite(sample[f]) or not params[f"sensor_range.{f}.min"] <= sample[f]
               <= params[f"sensor_range.{f}.max"] for f in uses)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_law_survives_any_input(strategy):
    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
    @given(params=valid_params(strategy),
           samples=st.lists(st.fixed_dictionaries({f: DT_VALUES if f == "dt_s" else VALUES for f in FIELDS}),
                            min_size=1, max_size=60))
    def check(params, samples):
        try:
            controller = make_controller(strategy, params, DT)
        except ParameterError as exc:
            # the one combination refused by name although each value is in range: LQR weights whose
            # Riccati problem is too ill-conditioned to solve (e.g. a 10 um tire-deflection scale beside a 2 m one)
            assert strategy == "clipped_lqr" and "no stabilising Riccati solution" in str(exc), exc
            assume(False)
        uses = controller.law.uses
        expected_count = 0
        for sample in samples:
            out = controller.step(Measurements(**sample))
            bad = invalid(sample, params, uses)
            expected_count += bad
            assert controller.invalid_input_count == expected_count
            assert math.isfinite(out.current_a) and params["i_min_a"] <= out.current_a <= params["i_max_a"]
            assert out.mode in (MODE_SOFT, MODE_HARD, MODE_CONTINUOUS, MODE_FAILSAFE)
            assert (out.mode == MODE_FAILSAFE) == bad
            expected_current = {MODE_FAILSAFE: params["failsafe_current_a"], MODE_SOFT: params["i_min_a"],
                                MODE_HARD: params["i_max_a"]}.get(out.mode, out.current_a)
            assert out.current_a == expected_current
            assert out.mode != MODE_CONTINUOUS or strategy == "passive" or isinstance(controller.law, ForceLaw)

    check()


ANY_VALUE = st.one_of(st.floats(), st.sampled_from(SPECIAL), st.integers(-2 ** 70, 2 ** 70), st.booleans(),
                      st.text(max_size=8), st.none(), st.lists(st.one_of(st.floats(), st.integers()), max_size=6),
                      st.lists(st.text(max_size=3), max_size=2))


@settings(max_examples=400, deadline=None, database=None)
@given(data=st.data())
def test_any_parameter_value_is_accepted_or_refused_by_name(data):
    """Whatever value a user gives any controller parameter (a params file, ``-p``, a set
    while running), it is either accepted, and then every law builds and steps with it, or
    refused with a ParameterError naming the parameter; nothing else escapes.
    """
    spec = data.draw(st.sampled_from(controller_specs()), label="parameter")
    value = data.draw(st.one_of(ANY_VALUE, spec_values(spec) if not isinstance(spec.default, list) else ANY_VALUE),
                      label="value")
    try:
        check_params({spec.name: value}, DT)
    except ParameterError as exc:
        assert spec.name in str(exc)
        return
    at_rest = Measurements(DT, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for strategy in STRATEGIES:
        assert math.isfinite(make_controller(strategy, {spec.name: value}, DT).step(at_rest).current_a)


NAMES = [s.name for s in controller_specs()] + ["strategy", "control_period_s"]
YAML_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10 ** 6, 10 ** 6), st.floats(), st.text(max_size=5)),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=8)
PRESETS = st.one_of(
    st.fixed_dictionaries({"controller": st.fixed_dictionaries({"ros__parameters": st.dictionaries(
        st.one_of(st.sampled_from(NAMES), st.text(max_size=6)), st.one_of(YAML_VALUES, st.floats()), max_size=5)})}),
    YAML_VALUES)


@settings(max_examples=300, deadline=None, database=None)
@given(doc=PRESETS)
def test_any_preset_file_builds_a_controller_or_fails_in_one_line_naming_it(tmp_path_factory, doc):
    """A controller preset of any structure and values: a controller, or one ParameterError
    line that starts with the file's name.
    """
    path = tmp_path_factory.mktemp("preset") / "preset.yaml"
    path.write_text(yaml.safe_dump(doc))
    try:
        controller = controller_from_preset(path)
    except ParameterError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        return
    assert math.isfinite(controller.step(Measurements(DT, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)).current_a)
