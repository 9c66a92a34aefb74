"""Interconnection, exact discretisation and the doubling scan vs references."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import cont2discrete

from pipeline.errors import PipelineError
from pipeline.sim.lti import LinearBlock, assemble, discretize, propagate, run_discrete, static_block


def test_propagate_equals_the_plain_recursion():
    rng = np.random.default_rng(0)
    Phi = rng.normal(size=(5, 5))
    Phi *= 0.95 / np.max(np.abs(np.linalg.eigvals(Phi)))
    f = rng.normal(size=(777, 5))
    x0 = rng.normal(size=5)
    expected = [x0]
    for k in range(f.shape[0]):
        expected.append(Phi @ expected[-1] + f[k])
    np.testing.assert_allclose(propagate(Phi, f, x0), np.array(expected), atol=1e-10)


def test_zoh_matrices_equal_scipy():
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0], [2.0]])
    Phi, G0, _ = discretize(A, B, 0.05, "zoh")
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), 0.05, method="zoh")
    np.testing.assert_allclose(Phi, Ad, atol=1e-12)
    np.testing.assert_allclose(G0, Bd, atol=1e-12)


def test_foh_is_exact_for_a_ramp():
    # x' = -x + t, x(0) = 0  ->  x = t - 1 + e^-t
    blk = LinearBlock("lag", np.array([[-1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1)), ("u",), ("x",))
    loop = assemble([blk], ("u",))
    t = np.arange(0, 3.0001, 0.1)
    _, y = run_discrete(loop, t[:, None], 0.1, hold="foh")
    np.testing.assert_allclose(y[:, 0], t - 1 + np.exp(-t), atol=1e-12)


def test_assembled_feedback_loop_has_the_closed_form_step_response():
    # plant 1/(s + 1), static controller k on the error r - y: y = k/(1+k) (1 - e^-(1+k) t)
    k = 3.0
    plant = LinearBlock("plant", np.array([[-1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1)), ("u",), ("y",))
    ctrl = static_block("ctrl", {"u": {"r": k, "y": -k}}, inputs=("r", "y"))
    loop = assemble([plant, ctrl], ("r",))
    t = np.arange(0, 2.0001, 0.01)
    _, y = run_discrete(loop, np.ones((t.size, 1)), 0.01)
    np.testing.assert_allclose(y[:, loop.outputs.index("y")], k / (1 + k) * (1 - np.exp(-(1 + k) * t)), atol=1e-12)
    assert np.linalg.eigvals(loop.A) == pytest.approx([-(1 + k)])
    np.testing.assert_allclose(expm(loop.A), np.exp(-(1 + k)))


def test_static_algebraic_loop_is_solved():
    # a = 0.5 b + w, b = 0.5 a  ->  a = w / 0.75
    a = static_block("a", {"a": {"b": 0.5, "w": 1.0}}, inputs=("b", "w"))
    b = static_block("b", {"b": {"a": 0.5}}, inputs=("a",))
    loop = assemble([a, b], ("w",))
    _, y = run_discrete(loop, np.ones((3, 1)), 0.1)
    np.testing.assert_allclose(y[:, loop.outputs.index("a")], 1 / 0.75)


def test_wiring_errors_are_clear():
    a = static_block("a", {"a": {"b": 1.0}}, inputs=("b",))
    b = static_block("b", {"b": {"a": 1.0}}, inputs=("a",))
    with pytest.raises(PipelineError, match="algebraic loop"):
        assemble([a, b], ())
    with pytest.raises(PipelineError, match="reads signal 'b'"):
        assemble([a], ())
    with pytest.raises(PipelineError, match="more than one block"):
        assemble([a, static_block("a2", {"a": {}}, inputs=())], ("b",))
    with pytest.raises(PipelineError, match="positive"):
        discretize(np.zeros((1, 1)), np.zeros((1, 1)), -0.01)
