"""Minimum TLC and maximum lateral acceleration of a reference path, on hand-made constant-curvature paths."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pipeline.hcr.optimality import path_tlc_and_lateral_acceleration, reference_optimality

V, LANE, CAR = 22.22, 3.6, 1.8
D = (LANE - CAR) / 2  # 0.9 m from a car edge to a lane edge on the centre


def _arc(radius: float, length: float, step: float = 0.05):
    """A path leaving the centreline of a straight road tangentially on a left arc of ``radius``."""
    s = np.arange(0.0, length + step / 2, step)
    return s, radius - np.sqrt(radius**2 - s**2)


def _parabola_tlc(y0, psi, rate):
    """Smallest positive root of y0 + V sin(psi) t + V cos(psi) rate t^2 / 2 = +-D (numpy.roots), capped at 20 s."""
    roots = []
    for edge in (D, -D):
        r = np.roots([0.5 * V * np.cos(psi) * rate, V * np.sin(psi), y0 - edge])
        roots += [x.real for x in r if abs(x.imag) < 1e-12 and x.real > 0]
    return min(roots + [20.0])


def test_constant_curvature_path_by_hand():
    radius = 500.0
    s, lateral = _arc(radius, 30.0)
    tlc, acc = path_tlc_and_lateral_acceleration(s, lateral, np.zeros_like(s), np.full_like(s, 1 / radius), V, LANE, CAR)
    # at the start: l = 0, psi = 0, psi' = V / R -> V^2 t^2 / (2 R) = D
    assert tlc[0] == pytest.approx(np.sqrt(2 * D * radius) / V, rel=1e-3)
    np.testing.assert_allclose(acc, V**2 / radius)
    # further on: the exact heading of the arc, psi = asin(s / R), psi' = V / (R cos psi), solved with numpy.roots
    for i in (100, 300, 500):
        psi = np.arcsin(s[i] / radius)
        assert tlc[i] == pytest.approx(_parabola_tlc(lateral[i], psi, V / (radius * np.cos(psi))), rel=1e-3)


def test_centred_straight_path_never_crosses():
    s = np.arange(0.0, 50.0, 0.5)
    tlc, acc = path_tlc_and_lateral_acceleration(s, np.zeros_like(s), np.zeros_like(s), np.zeros_like(s), V)
    assert (tlc == 20.0).all() and (acc == 0).all()


def test_per_direction_windows_of_a_reference():
    # a straight "road" with a left curve window at 100 m and a right one at 400 m; the path bends only
    # in the left window (radius 300 m arc), in the right window it is a tighter arc (radius 150 m)
    road = SimpleNamespace(curves=pd.DataFrame({"station_start": [100.0, 400.0], "direction": ["left", "right"]}),
                           curvature=lambda st: np.zeros_like(np.asarray(st, dtype=float)))
    station = np.arange(0.0, 600.0, 0.05)
    lateral = np.zeros_like(station)
    kappa = np.zeros_like(station)
    for start, radius, sign in ((100.0, 300.0, 1), (400.0, 150.0, -1)):
        inside = (station >= start) & (station <= start + 40)  # the arc goes on past the 10 m window
        x = station[inside] - start
        lateral[inside] = sign * (radius - np.sqrt(radius**2 - x**2))
        kappa[inside] = sign / radius
    ref = pd.DataFrame({"station": station, "lateral": lateral, "path_curvature": kappa})
    out = reference_optimality(ref, road, {"left": (0.0, 10.0), "right": (0.0, 10.0)}, V, LANE, CAR)
    assert out["left"][1] == pytest.approx(V**2 / 300, rel=1e-9)
    assert out["right"][1] == pytest.approx(V**2 / 150, rel=1e-9)
    # the minimum TLC of an arc that keeps bending is at the window's end: numpy.roots there (the right
    # arc is the mirror image, so its TLC is that of the same arc to the left)
    for direction, radius in (("left", 300.0), ("right", 150.0)):
        psi = np.arcsin(10.0 / radius)
        expected = _parabola_tlc(radius - np.sqrt(radius**2 - 100.0), psi, V / (radius * np.cos(psi)))
        assert out[direction][0] == pytest.approx(expected, rel=2e-3)
