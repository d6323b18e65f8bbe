"""What keeps a study's runs fast without changing a number (issue 31).

The batch hands its kernels one array layout whatever the batch's shape (else every study worker
compiles them again, minutes each); the compiled rainflow count equals the ``rainflow`` package's
cycle for cycle, bit for bit; the Wk design cached per rate is handed out as a fresh copy.
"""
import numpy as np
import pytest
import rainflow
from numba import types

from suspension_sim.analysis import iso2631
from suspension_sim.plant import kernel
from suspension_sim.plant.batch import STEP_BLOCK, harmonic_road, simulate_batch
from suspension_sim.plant.presets import load_plant_preset
from suspension_sim.stress.fatigue import rainflow_cycles
from suspension_ctrl.registry import make_controller


def _array_layouts(dispatcher) -> set[str]:
    return {arg.layout for signature in dispatcher.signatures for arg in signature if isinstance(arg, types.Array)}


def test_the_batch_kernels_see_one_layout_whatever_the_shape():
    """Runs longer than a block, a partial last group and two workers give the kernels C-contiguous arrays only.

    A strided view (the record's block of a long run) is another numba signature: compiled anew, not the one
    bootstrap warms with a 2-step run.
    """
    params = load_plant_preset("sedan_mr")
    n_steps = STEP_BLOCK + 500
    for n_runs, workers in ((1, 1), (3, 1), (5, 2)):
        road = harmonic_road([0.01] * n_runs, [1.0 + k for k in range(n_runs)])
        open_loop = simulate_batch(params, road, [0.5] * n_runs, 1e-3, 2, n_steps, workers=workers)
        closed = simulate_batch(params, road, None, 1e-3, 2, n_steps, workers=workers,
                                controllers=[make_controller("passive", {}, 1e-3) for _ in range(n_runs)])
        assert open_loop["z_s_m"].shape == closed["z_s_m"].shape == (n_runs, n_steps)
    assert _array_layouts(kernel.run_batch) == {"C"}
    assert _array_layouts(kernel.run_batch_closed_loop) == {"C"}


def _package_cycles(series) -> np.ndarray:
    rows = [(rng, mean, count) for rng, mean, count, _, _ in rainflow.extract_cycles(np.asarray(series, float))]
    return np.array(rows, dtype=float).reshape(-1, 3)


_RNG = np.random.default_rng(7)
SERIES = {
    "empty": [], "one": [1.0], "two": [1.0, 2.0], "flat": [3.0, 3.0, 3.0], "three": [1.0, 2.0, 1.0],
    "plateaus": [1.0, 2.0, 2.0, 3.0, 1.0, 1.0, 1.0, 4.0, 4.0],
    "astm_e1049": [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0],
    "noise": _RNG.normal(size=5001),
    "rounded noise (ties)": np.round(_RNG.normal(size=5000), 1),
    "random walk in Pa": np.cumsum(_RNG.normal(size=20000)) * 1e6,
}


@pytest.mark.parametrize("name", SERIES)
def test_compiled_rainflow_equals_the_package_bit_for_bit(name):
    ours, package = rainflow_cycles(SERIES[name]), _package_cycles(SERIES[name])
    assert ours.shape == package.shape
    assert ours.tobytes() == package.tobytes()


def test_wk_design_is_cached_but_handed_out_as_a_copy():
    first = iso2631.wk_sos(1000.0)
    first[:] = 0.0                       # a caller that scribbles on its sections
    again = iso2631.wk_sos(1000.0)
    assert np.any(again != 0.0)
    assert again.tobytes() == iso2631._designed_sos.__wrapped__(1000.0, "k").tobytes()


def _files(folder) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("scheduler", ["inprocess", "local"])
def test_a_report_drawn_on_the_executor_equals_the_one_drawn_here(tmp_path, scheduler):
    """Figures drawn as executor tasks (scratch folder, bytes back) give the very files of the report drawn here."""
    from study_tables import setting, table
    from suspension_sim.study import load_study
    from suspension_sim.study.execution import open_executor
    from suspension_sim.study.report import write_report

    settings = [setting("skyhook", 0.85, 0.18, 0.9), setting("mix1", 0.98, 0.28, 0.65)]
    settings += [setting(f"passive {a:g} A", c, h, s, family="mr_current", value=a)
                 for a, c, h, s in ((0.0, 1.0, 0.30, 0.8), (1.0, 1.2, 0.25, 0.6), (2.0, 1.5, 0.20, 0.5))]
    runs = table(settings, roads=4, severity=np.linspace(0.8, 1.2, 4))
    study = load_study("smoke")
    write_report(study, runs, tmp_path / "here")
    with open_executor(scheduler, 1 if scheduler == "local" else None) as executor:
        write_report(study, runs, tmp_path / "there", executor)
    here, there = _files(tmp_path / "here"), _files(tmp_path / "there")
    assert any(name.startswith("figures/box_") for name in here) and "figures/fatigue_damage_per_km.png" in here
    assert here.keys() == there.keys()
    assert [name for name in here if here[name] != there[name]] == []


def test_a_components_unit_solutions_are_solved_once_and_equal_fresh_solves():
    from suspension_sim.stress.component import load_component

    component = load_component("lower_a_arm")
    u_static, influence = component.unit_solutions
    P = component.load_matrix()
    assert u_static.tobytes() == component.model.static(P @ component.static_forces()).tobytes()
    assert influence.tobytes() == component.model.static(P).tobytes()
    assert component.unit_solutions[1] is influence                  # the cached solution, not a new solve
    assert not u_static.flags.writeable and not influence.flags.writeable
