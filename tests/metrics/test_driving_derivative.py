"""time_derivative: numpy.gradient's non-uniform second-order derivative, bit for bit, with the
coefficients shared by the signals of one run (the Frenet kinematics take three per run)."""

import numpy as np
import pytest

from pipeline.metrics.driving import frenet_kinematics, time_derivative


@pytest.mark.parametrize("n", [2, 3, 4, 17, 18_000])
def test_equals_numpy_gradient_exactly(n):
    rng = np.random.default_rng(n)
    t = np.cumsum(rng.uniform(0.009, 0.011, n))  # jittered 100 Hz: numpy's non-uniform path
    derivative = time_derivative(t)
    for f in (rng.normal(size=n), np.sin(t), np.r_[np.nan, rng.normal(size=n - 1)]):
        expected = np.gradient(f, t, edge_order=2 if n > 2 else 1)
        np.testing.assert_array_equal(derivative(f), expected)


def test_frenet_kinematics_unchanged_on_a_constant_offset_arc():
    t = np.arange(0, 2, 0.01)
    k = frenet_kinematics(t, 20 * t, np.full_like(t, 0.5), np.full_like(t, 0.01))
    np.testing.assert_allclose(k.lateral_acc_mps2, 20 * (1 - 0.005) * 0.01 * 20, rtol=1e-12)
