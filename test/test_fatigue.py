"""Fatigue: ASTM E1049 rainflow example, Miner's rule, Basquin S-N curve and Goodman."""
import math

import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.stress import SNCurve, get_material, miner_damage, rainflow_cycles, sn_curve_for


def test_rainflow_counts_astm_e1049_example():
    # ASTM E1049-85 (2017), section 5.4.4 / Fig. 6: the textbook peak-valley sequence.
    cycles = rainflow_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2])
    counts = {}
    for rng, _, n in cycles:
        counts[rng] = counts.get(rng, 0.0) + n
    assert counts == {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


def test_sn_curve_passes_through_its_anchor_points():
    hsla = get_material("hsla")
    curve = SNCurve.from_ultimate(hsla, f_1e3=0.9, endurance_cycles=1e6, marin_factor=0.6, mean_stress="none")
    su = 650e6
    assert curve.cycles_to_failure(0.9 * su) == pytest.approx(1e3)
    assert curve.cycles_to_failure(0.6 * 0.5 * su) == pytest.approx(1e6)
    assert curve.endurance_pa == pytest.approx(0.3 * su)
    # Below the knee: Basquin continues (the straight log-log line through both anchors),
    # the cutoff rule gives infinite life.
    below = 0.25 * su
    basquin_n = 1e3 * 10.0 ** (3.0 * math.log10(0.25 / 0.9) / math.log10(0.3 / 0.9))
    assert curve.cycles_to_failure(below) == pytest.approx(basquin_n, rel=1e-9) and basquin_n > 2e6
    cut = SNCurve.from_ultimate(hsla, 0.9, 1e6, 0.6, "none", "cutoff")
    assert cut.cycles_to_failure(below) == np.inf


def test_miner_damage_of_constant_amplitude_is_n_over_N():
    curve = sn_curve_for(get_material("aisi_1040"))
    amplitude, n = 200e6, 500
    t = np.linspace(0.0, n, 40 * n + 1)
    stress = amplitude * np.sin(2 * np.pi * t)
    damage = miner_damage(rainflow_cycles(stress), curve)
    assert damage == pytest.approx(n / curve.cycles_to_failure(amplitude), rel=2e-3)


def test_goodman_mean_stress_correction():
    curve = SNCurve.from_ultimate(get_material("hsla"), mean_stress="goodman")
    su = 650e6
    assert curve.equivalent_amplitude(100e6, 0.0) == pytest.approx(100e6)
    assert curve.equivalent_amplitude(100e6, su / 2) == pytest.approx(200e6)
    assert curve.equivalent_amplitude(100e6, -su / 2) == pytest.approx(100e6)   # compression not credited
    assert curve.equivalent_amplitude(100e6, su) == np.inf
    # A tensile mean shortens life.
    assert curve.cycles_to_failure(150e6, 200e6) < curve.cycles_to_failure(150e6, 0.0)


def test_fatigue_parameters_are_checked():
    with pytest.raises(ParameterError, match="marin_factor"):
        SNCurve.from_ultimate(get_material("hsla"), marin_factor=2.0)
    with pytest.raises(ParameterError, match="mean_stress"):
        SNCurve.from_ultimate(get_material("hsla"), mean_stress="gerber")
    with pytest.raises(ParameterError, match="1-D"):
        rainflow_cycles(np.zeros((3, 3)))
