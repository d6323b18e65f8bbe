"""Road inputs: shapes, time-to-distance conversion, ISO 8608 statistics, CSV, errors."""
import math

import numpy as np
import pytest
from scipy import signal

from suspension_common.params import ParameterError
from suspension_sim.road import (ISO8608Road, MeasuredProfile, RoadSequence, HalfSineBump, make_road,
                                 standard_bumps, ROAD_PARAMETERS, ROAD_TYPES)


def test_half_sine_bumps_in_a_row():
    r = make_road({"type": "half_sine", "height_m": 0.05, "length_m": 4.0, "start_m": 2.0, "count": 2, "gap_m": 6.0})
    x = np.array([0.0, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0, 14.0, 16.0, 17.0, 30.0])
    h = 0.05 * np.sin(np.pi * np.array([0, 0, 0.25, 0.5, 0, 0, 0, 0.5, 0, 0, 0]))
    h[[4, 5, 6]] = 0.0
    np.testing.assert_allclose(r.height_m(x), h, atol=1e-15)


def test_step_and_sine_bump_share_the_peak():
    x = np.linspace(0, 10, 10001)
    step = make_road({"type": "step", "height_m": 0.08, "length_m": 2.0, "start_m": 3.0}).height_m(x)
    sine = make_road({"type": "sine_bump", "height_m": 0.08, "length_m": 2.0, "start_m": 3.0}).height_m(x)
    assert step.max() == sine.max() == pytest.approx(0.08)
    assert np.all(step[(x >= 3.0) & (x < 5.0)] == 0.08) and np.all(step[(x < 3.0) | (x >= 5.0)] == 0.0)
    assert sine[np.argmin(np.abs(x - 4.0))] == pytest.approx(0.08)
    assert np.max(np.abs(np.diff(sine))) < 1e-3 * 0.08 * 2 * np.pi   # no jumps


def test_standard_bumps_are_sagittas_of_the_circles():
    table = standard_bumps()
    b = table["peru_25kph"]
    assert b["chord_m"] == 3.5 and b["height_m"] == pytest.approx(15 - math.sqrt(15 ** 2 - 1.75 ** 2))
    for name in ("peru_30kph", "peru_35kph", "peru_40kph", "peru_45kph", "peru_50kph"):
        assert 0.095 < table[name]["height_m"] < 0.105   # all ~10 cm high
    r = make_road({"type": "standard_bump", "standard_bump": "sweeper_b"})
    assert r.height_m(np.array([2.0]))[0] == pytest.approx(0.1)


def test_harmonic_by_frequency_is_y_sin_w_t():
    v, f = 12.0, 3.0
    r = make_road({"type": "harmonic", "amplitude_m": 0.02, "frequency_hz": f}, speed_mps=v)
    t = np.linspace(0, 2, 501)
    np.testing.assert_allclose(r.height_m(v * t), 0.02 * np.sin(2 * np.pi * f * t), atol=1e-12)
    by_length = make_road({"type": "harmonic", "amplitude_m": 0.02, "wavelength_m": v / f})
    np.testing.assert_allclose(by_length.height_m(v * t), r.height_m(v * t), atol=1e-15)
    with pytest.raises(ParameterError, match="speed_mps"):
        make_road({"type": "harmonic", "frequency_hz": 2.0})


@pytest.mark.parametrize("law", ["linear", "log"])
def test_sweep_frequency_follows_the_law(law):
    v, f0, f1, dur = 10.0, 0.5, 20.0, 8.0
    r = make_road({"type": "sweep", "amplitude_m": 0.01, "f_start_hz": f0, "f_end_hz": f1,
                   "sweep_duration_s": dur, "sweep_law": law}, speed_mps=v)
    t = np.arange(0, dur, 1e-4)
    z = r.height_m(v * t)
    up = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    f_est = 1.0 / np.diff(t[up])
    t_mid = 0.5 * (t[up][1:] + t[up][:-1])
    f_law = f0 + (f1 - f0) * t_mid / dur if law == "linear" else f0 * (f1 / f0) ** (t_mid / dur)
    np.testing.assert_allclose(f_est, f_law, rtol=0.02)
    assert r.height_m(np.array([v * dur + 1.0]))[0] == 0.0


def test_stepped_sine_dwells_whole_cycles():
    v, freqs = 5.0, [1.0, 2.0, 4.0]
    r = make_road({"type": "stepped_sine", "amplitude_m": 0.01, "frequencies_hz": freqs, "cycles_per_step": 3},
                  speed_mps=v)
    np.testing.assert_allclose(r.ends_m, np.cumsum([3 * v / f for f in freqs]))
    t = np.linspace(0, 3 / 1.0, 301)   # first dwell
    np.testing.assert_allclose(r.height_m(v * t[:-1]), 0.01 * np.sin(2 * np.pi * t[:-1]), atol=1e-12)
    x = np.linspace(0, r.ends_m[-1], 100001)
    assert np.max(np.abs(np.diff(r.height_m(x)))) < 0.01 * 2 * np.pi * 4.0 / v * (x[1] - x[0]) * 1.01


def test_sequence_places_segments_in_local_distance():
    seq = make_road({"type": "sequence", "segments": [
        "type=flat;segment_length_m=5",
        {"type": "half_sine", "height_m": 0.1, "length_m": 2.0, "segment_length_m": 10.0},
        "type=harmonic;amplitude_m=0.01;wavelength_m=4;segment_length_m=inf"]})
    assert isinstance(seq, RoadSequence)
    np.testing.assert_allclose(seq.height_m(np.array([4.0, 6.0, 16.0, 116.0])), [0.0, 0.1, 0.01, 0.01],
                               atol=1e-12)
    with pytest.raises(ParameterError, match="segment_length_m"):
        make_road({"type": "sequence", "segments": ["type=flat"]})


def _iso_band_psd(road, length_m=800.0, dx=0.05):
    x = np.arange(0.0, length_m, dx)
    f, p = signal.welch(road.height_m(x), fs=1.0 / dx, nperseg=4096)
    return f, p


def test_iso8608_psd_follows_the_class_line():
    road = ISO8608Road("D", seed=3, n_components=800)
    f, p = _iso_band_psd(road)
    edges = np.geomspace(0.03, 2.5, 8)        # octave-ish bands across the synthesised range
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        ratio = np.mean(p[band] / road.gd_m3(f[band]))
        assert 0.7 < ratio < 1.4, (lo, hi, ratio)
    assert road.gd_m3(0.1) == pytest.approx(1024e-6)


#: ISO 8608 geometric-mean Gd(n0 = 0.1 cycles/m) of classes A-H [m^3] (published values).
ISO8608_GD_N0_M3 = dict(zip("ABCDEFGH", np.array([16, 64, 256, 1024, 4096, 16384, 65536, 262144]) * 1e-6))


def test_iso8608_one_seed_doubles_the_height_exactly_per_class():
    """Gd scales by 4 per class and the phases come from the seed alone: every height doubles
    exactly (powers of two are exact in binary floating point), so does the RMS.
    """
    x = np.arange(0.0, 300.0, 0.013)
    heights = [ISO8608Road(c, seed=4).height_m(x) for c in "ABCDEFGH"]
    for lower, upper in zip(heights[:-1], heights[1:]):
        assert np.array_equal(upper, 2.0 * lower)
        assert np.std(upper) == 2.0 * np.std(lower)


@pytest.mark.parametrize("iso_class", list("ABCDEFGH"))
def test_iso8608_rms_matches_the_integral_of_the_class_line(iso_class):
    """Over L = 1000 m every component (n_i = 0.02 + (i + 1/2) 0.002 cycles/m) makes an odd
    whole number of cycles, so on the grid nodes the cosines are orthogonal and the mean
    square is sum a_i^2 / 2 = sum Gd(n_i) dn for any phases: the midpoint rule of the
    integral of Gd over the band. Its error for the convex n^-2 line is bounded by the number
    of components: 0 <= integral - sum <= dn^2/24 (dn f''(n_min) + f'(n_max) - f'(n_min)).
    """
    n_min, dn, n_components = 0.02, 0.002, 1400
    n_max = n_min + n_components * dn
    road = ISO8608Road(iso_class, seed=9, n_min_cpm=n_min, n_max_cpm=n_max, n_components=n_components,
                       grid_step_m=0.01)
    mean_square = np.mean(road.height_m(np.arange(100_000) * 0.01) ** 2)
    c = ISO8608_GD_N0_M3[iso_class] * 0.1 ** 2                   # Gd(n) = c n^-2
    integral = c * (1.0 / n_min - 1.0 / n_max)
    bound = dn ** 2 / 24.0 * (dn * 6.0 * c / n_min ** 4 - 2.0 * c / n_max ** 3 + 2.0 * c / n_min ** 3)
    assert integral - bound - 1e-9 * integral <= mean_square <= integral * (1.0 + 1e-9)
    assert bound / integral < 2e-3                                  # 1400 components: within 0.2 % of the variance
    assert road.rms_m() == pytest.approx(math.sqrt(integral), rel=1e-12)


def test_iso8608_is_seeded_and_independent_of_query_chunking():
    a = ISO8608Road("B", seed=5, n_components=200)
    b = ISO8608Road("B", seed=5, n_components=200)
    x = np.linspace(0, 120, 20001)
    whole = a.height_m(x)
    parts = np.concatenate([b.height_m(x[:7000]), b.height_m(x[7000:])])
    assert np.array_equal(whole, parts)
    assert not np.allclose(ISO8608Road("B", seed=6, n_components=200).height_m(x), whole)


def test_iso8608_fade_in_starts_at_zero():
    r = make_road({"type": "iso8608", "iso_class": "E", "fade_in_m": 5.0, "n_components": 100}, seed=2)
    assert r.height_m(np.array([0.0]))[0] == 0.0


def test_measured_profile_from_csv(tmp_path):
    path = tmp_path / "profile.csv"
    path.write_text("distance_m,height_m\n0.0,0.0\n1.0,0.01\n3.0,-0.01\n")
    r = make_road({"type": "csv", "csv_path": str(path), "start_m": 1.0})
    np.testing.assert_allclose(r.height_m(np.array([0.0, 1.5, 2.0, 3.0, 10.0])), [0.0, 0.005, 0.01, 0.0, -0.01])
    bad = tmp_path / "bad.csv"
    bad.write_text("0.0,0.0\n2.0,0.01\n1.0,0.02\n")
    with pytest.raises(ParameterError) as err:
        MeasuredProfile(bad)
    assert "strictly increasing" in str(err.value) and "2.0" in str(err.value) and "bad.csv" in str(err.value)
    with pytest.raises(ParameterError, match="does not exist"):
        MeasuredProfile(tmp_path / "none.csv")


def test_bad_road_parameters():
    with pytest.raises(ParameterError, match="road.iso_class|iso_class = 'Z'"):
        make_road({"type": "iso8608", "iso_class": "Z"})
    with pytest.raises(ParameterError, match="type = 'gravel'"):
        make_road({"type": "gravel"})
    with pytest.raises(ParameterError, match="length_m"):
        HalfSineBump(0.05, 0.0)
    with pytest.raises(ParameterError, match="unknown parameter"):
        make_road({"type": "flat", "heigth_m": 0.1})
    assert {s.name for s in ROAD_PARAMETERS} >= {"type", "iso_class", "height_m", "csv_path"}
    assert "iso8608" in ROAD_TYPES


def test_iso8608_grid_nodes_are_the_sum_of_cosines():
    road = ISO8608Road("C", seed=7, n_components=300, grid_step_m=0.01)
    j = np.array([0, 1, 511, 512, 513, 20000, 123457])
    x = j * 0.01
    direct = [np.sum(road.amplitude_m * np.cos(2 * np.pi * road.n_cpm * xi + road.phase_rad)) for xi in x]
    np.testing.assert_allclose(road.height_m(x), direct, rtol=0, atol=1e-12)
    dn = road.n_cpm[1] - road.n_cpm[0]
    np.testing.assert_allclose(road.amplitude_m, np.sqrt(2 * 256e-6 * (road.n_cpm / 0.1) ** -2 * dn))


def test_an_iso_road_is_made_once_per_process_and_equals_one_made_afresh():
    """make_road shares one ISO road per parameters and seed (studies run each road many times); the heights are
    those of a road built on its own, and its tables cannot be written to.
    """
    spec = {"type": "iso8608", "iso_class": "C", "fade_in_m": 5.0}
    shared = make_road(spec, 20.0, seed=7)
    assert make_road(dict(spec), 20.0, seed=7) is shared and make_road(spec, 20.0, seed=8) is not shared
    x = np.linspace(-1.0, 900.0, 5001)
    alone = ISO8608Road("C", 7, fade_in_m=5.0)
    assert alone is not shared and np.array_equal(shared.height_m(x), alone.height_m(x))
    with pytest.raises(ValueError):
        shared._cos_offset[0, 0] = 1.0
