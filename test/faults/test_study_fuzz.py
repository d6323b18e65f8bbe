"""Property-based fuzz of a study's files (issue 29): flipped and truncated bytes in its chunk and results
Parquet files, and mutated fields of its study YAML.

Never a traceback (only the suite's one-line ParameterError), never a wrong row count: a damaged chunk is set
aside and its runs recomputed, so the resumed study ends with exactly the rows of the undamaged one; a damaged
results.parquet is refused by load_results and rebuilt by the study; a mutated study file loads (and then
names as many runs as it generates) or is refused in one line. Bounded: a few dozen examples, no deadline.
"""
from __future__ import annotations

import itertools
import shutil

import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from suspension_common.params import ParameterError
from suspension_sim.study import load_results, load_study
from suspension_sim.study.execution import InProcessExecutor, execute_study
from test_study_faults import SMALL, same_rows, write_study

FUZZ = settings(max_examples=25, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
_names = itertools.count()


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """The small study finished in process: (study, its folder, the rows)."""
    folder = tmp_path_factory.mktemp("fuzz_study")
    study = load_study(write_study(folder / "small.yaml", SMALL))
    out = folder / "out"
    return study, out, execute_study(study, out, InProcessExecutor(), log=lambda s: None)


@FUZZ
@given(which=st.integers(0, 15), position=st.floats(0.0, 1.0), flips=st.binary(min_size=1, max_size=8),
       truncate=st.booleans())
def test_damaged_study_files_never_give_a_traceback_or_other_rows(finished, which, position, flips, truncate):
    study, out, reference = finished
    copy = out.parent / f"copy_{next(_names)}"
    shutil.copytree(out, copy)
    files = [*sorted((copy / "chunks").glob("*.parquet")), copy / "results.parquet"]
    target = files[which % len(files)]
    data = target.read_bytes()
    offset = min(int(position * len(data)), len(data) - 1)
    if truncate:
        damaged = data[:offset]
    else:
        damaged = data[:offset] + bytes(a ^ (b or 1) for a, b in zip(data[offset:], flips)) + \
            data[offset + len(flips):]
    target.write_bytes(damaged)
    if target.name == "results.parquet":
        with pytest.raises(ParameterError, match="damaged"):
            load_results(copy)
    lines = []
    same_rows(execute_study(study, copy, InProcessExecutor(), log=lines.append), reference)
    same_rows(load_results(copy), reference)
    if target.name != "results.parquet":
        assert any(target.name in line and "damaged" in line for line in lines), lines


#: Values a user (or a bad merge) could put in any field.
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 6, 10 ** 6),
                   st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e308, -1e308, 0.0, -1.0]),
                   st.text(max_size=12), st.lists(st.floats(-10.0, 10.0), max_size=3),
                   st.dictionaries(st.text(max_size=5), st.integers(-3, 3), max_size=2))


def _leaves(d: dict, prefix: tuple = ()) -> list[tuple]:
    out = []
    for key, value in d.items():
        out += _leaves(value, (*prefix, key)) if isinstance(value, dict) and value else [(*prefix, key)]
    return out


@FUZZ
@given(data=st.data())
def test_mutated_study_file_loads_or_is_refused_in_one_line(data, tmp_path):
    body = yaml.safe_load(SMALL)
    path = data.draw(st.sampled_from(_leaves(body)))
    node = body
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = data.draw(VALUES)
    file = tmp_path / f"mutated_{next(_names)}.yaml"
    file.write_text(yaml.safe_dump({"study": {"ros__parameters": body}}))
    try:
        study = load_study(file)
    except ParameterError as exc:
        assert str(exc).strip()         # the message a tool prints as its one line
        return
    assert study.n_runs > 0
    if study.n_runs <= 200:
        assert len(list(study.iter_runs())) == study.n_runs == len({r.key for r in study.iter_runs()})
