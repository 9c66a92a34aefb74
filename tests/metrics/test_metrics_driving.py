"""Driving metrics against the reference SRR implementation and closed-form motions."""

from pathlib import Path

import numpy as np
import pytest
import scipy.io as sio

from pipeline.metrics.driving import (
    frenet_kinematics,
    sd_lateral_position,
    steering_reversal_rate,
    steering_reversal_rates,
    time_to_line_crossing,
)

ROOT = Path(__file__).resolve().parents[2]
V = 22.22
MARGIN = (3.6 - 1.8) / 2


@pytest.fixture(scope="module")
def sequences():
    m = sio.loadmat(ROOT / "data/raw/srr/TestSequences.mat")
    return m, float(m["SampleRate_Hz"][0, 0])


@pytest.mark.parametrize("name, gap, cutoff, published", [
    ("Baseline", 3.0, 0.6, 12.0),
    ("VisualTask", 3.0, 0.6, 19.2),
    ("Baseline", 0.1, 2.0, 64.8),
    ("CognitiveTask", 0.1, 2.0, 132.0),
])
def test_srr_matches_markkula_engstrom_published_values(sequences, name, gap, cutoff, published):
    m, fs = sequences
    angle = m[f"TestSequence_CurvedRoad{name}_deg"][:, 0].astype(float)
    # 751 samples at 30 Hz = 25 s: one reversal is 2.4 /min, so agreement to 1e-9 is an exact count
    assert steering_reversal_rate(angle, fs, gap, cutoff) == pytest.approx(published, abs=1e-9)


def test_srr_rows_equal_single_sequences(sequences):
    m, fs = sequences
    rows = np.vstack([m[f"TestSequence_CurvedRoad{n}_deg"][:, 0] for n in ("Baseline", "VisualTask", "CognitiveTask")])
    np.testing.assert_allclose(steering_reversal_rates(rows, fs, 3.0, 0.6), [12.0, 19.2, steering_reversal_rate(rows[2], fs, 3.0, 0.6)])


def test_srr_of_a_triangle_wave_by_hand():
    # unfiltered triangle wave of amplitude 5 deg, period 10 s, starting at its minimum, over 60 s.
    # Stationary points: the first sample, peaks at 5, 15, .., 55 s, troughs at 10, .., 50 s (the
    # last sample is never one). Upward reversals: 6 peaks, each 10 deg above the previous trough;
    # downward: 5 troughs -> 11 reversals in 60 s = 11 /min. With a 10.5 deg gap none counts.
    t = np.arange(0, 60.0001, 0.1)
    tri = 5 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * t / 10 - np.pi / 2))
    assert steering_reversal_rate(tri, 10.0, 2.0, None) == pytest.approx(11.0)
    assert steering_reversal_rate(tri, 10.0, 10.5, None) == 0.0


def straight_line(psi_e, y0=0.0, n=150, fs=100.0):  # 1.5 s: still inside the lane
    t = np.arange(n) / fs
    return t, V * np.cos(psi_e) * t, y0 + V * np.sin(psi_e) * t, np.zeros(n)


def tlc_of(t, s, y, kappa, cap=20.0):
    k = frenet_kinematics(t, s, y, kappa)
    return time_to_line_crossing(y, k.heading_error_rad, k.heading_error_rate_radps, k.speed_mps, 3.6, 1.8, cap)


def test_tlc_straight_line_closed_form():
    psi = 0.02
    t, s, y, kappa = straight_line(psi, y0=0.1)
    tlc = tlc_of(t, s, y, kappa)
    np.testing.assert_allclose(tlc, (MARGIN - y) / (V * np.sin(psi)), rtol=1e-9)
    # drifting right: the right edges meet
    t, s, y, kappa = straight_line(-psi, y0=0.1)
    np.testing.assert_allclose(tlc_of(t, s, y, kappa), (MARGIN + y) / (V * np.sin(psi)), rtol=1e-9)


def test_tlc_parallel_to_the_lane_is_capped_and_over_the_line_is_zero():
    t, s, y, kappa = straight_line(0.0, y0=0.2)
    np.testing.assert_array_equal(tlc_of(t, s, y, kappa, cap=7.0), 7.0)
    t, s, y, kappa = straight_line(0.0, y0=MARGIN + 0.01)
    np.testing.assert_array_equal(tlc_of(t, s, y, kappa), 0.0)


def test_tlc_constant_curvature_path_on_a_straight_road():
    # the car drives a left circle of curvature kc from y = 0, heading along the road
    kc = 1 / 204.0
    fs = 100.0
    t = np.arange(0, 0.8, 1 / fs)  # the left edge reaches the lane edge at 0.86 s
    arc = kc * V * t
    s, y = np.sin(arc) / kc, (1 - np.cos(arc)) / kc
    tlc = tlc_of(t, s, y, np.zeros_like(t))
    # closed form of the second-order prediction with psi_e = kc V t, psi_e' = kc V
    a, b, c = 0.5 * V * np.cos(arc) * kc * V, V * np.sin(arc), -(MARGIN - y)
    parabolic = (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)
    np.testing.assert_allclose(tlc, parabolic, rtol=1e-5)
    # and the exact crossing of the circle with the lane edge is within 0.1 %
    exact = np.arccos(1 - MARGIN * kc) / (kc * V) - t
    np.testing.assert_allclose(tlc, exact, rtol=1e-3)


def test_concentric_arc_no_crossing_and_lateral_acceleration():
    # constant offset y on an arc of radius R: no line crossing; a_lat = V_car^2 / (R - y)
    radius, y0, s_dot = 204.0, 0.3, 22.22
    t = np.arange(0, 3, 0.01)
    s = s_dot * t
    y = np.full_like(t, y0)
    kappa = np.full_like(t, 1 / radius)
    k = frenet_kinematics(t, s, y, kappa)
    v_car = s_dot * (1 - y0 / radius)
    np.testing.assert_allclose(k.speed_mps, v_car, rtol=1e-12)
    np.testing.assert_allclose(k.lateral_acc_mps2, v_car ** 2 / (radius - y0), rtol=1e-9)
    np.testing.assert_array_equal(tlc_of(t, s, y, kappa, cap=15.0), 15.0)
    # the mirrored right curve gives the mirrored acceleration
    k_right = frenet_kinematics(t, s, -y, -kappa)
    np.testing.assert_allclose(k_right.lateral_acc_mps2, -v_car ** 2 / (radius - y0), rtol=1e-9)


def test_lateral_acceleration_of_a_lateral_sine_on_a_straight():
    # y = A sin(w t), s = V t: a_lat = V psi_e' -> peak about A w^2 (small slopes)
    amp, w = 0.5, 2 * np.pi * 0.2
    t = np.arange(0, 10, 0.001)
    k = frenet_kinematics(t, V * t, amp * np.sin(w * t), np.zeros_like(t))
    # exact: psi_e = atan(A w cos(w t) / V); psi_e' = -A w^2 sin / V / (1 + (A w cos / V)^2)
    psi_dot = -amp * w ** 2 * np.sin(w * t) / V / (1 + (amp * w * np.cos(w * t) / V) ** 2)
    speed = np.hypot(V, amp * w * np.cos(w * t))
    np.testing.assert_allclose(k.lateral_acc_mps2[5:-5], (speed * psi_dot)[5:-5], atol=1e-5)


def test_sdlp_by_hand():
    assert sd_lateral_position(np.array([1.0, 2.0, 3.0, 4.0])) == pytest.approx(np.sqrt(5 / 3))
    rows = np.array([[0.0, 2.0, np.nan], [1.0, 1.0, 1.0]])
    np.testing.assert_allclose(sd_lateral_position(rows, axis=1), [np.sqrt(2.0), 0.0])


def test_tlc_from_the_kinematics_rates_equals_tlc_from_heading_and_speed():
    """The curve metrics take TLC from y' and s'(1 - kappa y): the same prediction as from psi_e and V."""
    from pipeline.metrics.driving import time_to_line_crossing_from_rates

    rng = np.random.default_rng(3)
    t = np.arange(0, 60, 0.01)
    y = 0.6 * np.sin(0.8 * t) + 0.3 * np.sin(2.3 * t + 1) + 0.002 * rng.normal(size=t.size).cumsum()
    kappa = 0.005 * np.sin(0.2 * t)
    k = frenet_kinematics(t, 22.0 * t, y, kappa)
    want = time_to_line_crossing(y, k.heading_error_rad, k.heading_error_rate_radps, k.speed_mps, 3.6, 1.8, 20.0)
    got = time_to_line_crossing_from_rates(y, k.lateral_rate_mps, k.along_rate_mps, k.heading_error_rate_radps, 3.6, 1.8, 20.0)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)
    capped = time_to_line_crossing_from_rates(y, k.lateral_rate_mps, k.along_rate_mps, k.heading_error_rate_radps, 3.6, 1.8, 2.0)
    assert (want == 0).any() and ((want > 0) & (want < 20)).mean() > 0.5 and (capped == 2.0).any()


def test_tlc_from_rates_on_a_straight_path_is_margin_over_lateral_rate():
    from pipeline.metrics.driving import time_to_line_crossing_from_rates

    # to the left edge from 0.2 m; to the left edge from -0.3 m; to the right edge from -0.3 m; parallel
    tlc = time_to_line_crossing_from_rates([0.2, -0.3, -0.3, 0.1], [0.5, 0.25, -0.25, 0.0], [22.0] * 4, [0.0] * 4)
    np.testing.assert_allclose(tlc, [(0.9 - 0.2) / 0.5, (0.9 + 0.3) / 0.25, (0.9 - 0.3) / 0.25, 20.0], rtol=1e-12)


def test_first_positive_root_with_the_shared_terms_is_the_plain_one_bit_for_bit():
    # TLC passes b*b and 4a, computed once for both lane edges; the roots must not change, also
    # where the quadratic degenerates (a = 0, b = 0), has no real root, or meets NaN and inf
    from pipeline.metrics.driving import _first_positive_root

    rng = np.random.default_rng(3)
    n = 20_000

    def values():
        x = rng.standard_normal(n) * rng.choice([1e-200, 1e-6, 1.0, 1e6], n)
        x[rng.random(n) < 0.05] = 0.0
        x[rng.random(n) < 0.01] = np.nan
        x[rng.random(n) < 0.01] = np.inf
        return x

    a, b, c = values(), values(), values()
    with np.errstate(all="ignore"):
        shared = _first_positive_root(a, b, c, b_squared=b * b, four_a=4.0 * a)
    plain = _first_positive_root(a, b, c)
    np.testing.assert_array_equal(shared, plain)
    assert not np.isnan(plain).any() and (plain > 0).all()  # a root is positive, or inf
    # by hand: tau^2 - 3 tau + 2 = (tau - 1)(tau - 2); tau^2 + 1 has no real root; 2 tau - 4 = 0
    np.testing.assert_array_equal(_first_positive_root(np.array([1.0, 1.0, 0.0]), np.array([-3.0, 0.0, 2.0]),
                                                       np.array([2.0, 1.0, -4.0])), [1.0, np.inf, 2.0])
