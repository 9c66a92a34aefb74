"""Blocks vs closed-form step responses; controller signs; sharing."""

import math

import numpy as np
import pytest

from pipeline.sim import Config, ControllerConfig, WheelConfig
from pipeline.sim.blocks import (
    driver_torque_block,
    feedback_block,
    feedforward_block,
    first_order_lag_block,
    lead_lag_block,
    pade_delay_block,
    sharing_gains,
    wheel_block,
)
from pipeline.sim.lti import assemble, run_discrete

DT = 0.001
T = np.arange(0, 2.0 + DT / 2, DT)


def step_response(block, signal_in, signal_out, amplitude=1.0):
    loop = assemble([block], exogenous=(signal_in,))
    _, y = run_discrete(loop, np.full((T.size, 1), amplitude), DT)
    return y[:, loop.outputs.index(signal_out)]


@pytest.mark.parametrize("wheel", [WheelConfig(J_w=0.005, B_w=0.03, K_w=1.0), WheelConfig(J_w=0.0258, B_w=0.1114, K_w=0.4984)])
def test_wheel_torque_step_is_the_underdamped_second_order_response(wheel):
    T0 = 0.3
    wn = math.sqrt(wheel.K_w / wheel.J_w)
    zeta = wheel.B_w / (2 * math.sqrt(wheel.K_w * wheel.J_w))
    wd = wn * math.sqrt(1 - zeta**2)
    expected = T0 / wheel.K_w * (1 - np.exp(-zeta * wn * T) * (np.cos(wd * T) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * T)))
    got = step_response(wheel_block(wheel), "torque_wheel", "steer", T0)
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_pade_step_is_one_minus_two_exp():
    tau = 0.04
    got = step_response(pade_delay_block("p", tau, "a", "b"), "a", "b")
    np.testing.assert_allclose(got, 1 - 2 * np.exp(-2 * T / tau), atol=1e-9)
    assert got[0] == pytest.approx(-1.0)  # the non-minimum-phase start of (1 - tau s/2)/(1 + tau s/2)


def test_lead_lag_step():
    got = step_response(lead_lag_block("ll", 3.0, 1.0, "a", "b"), "a", "b")
    np.testing.assert_allclose(got, 1 + (3.0 - 1.0) * np.exp(-T / 1.0), atol=1e-9)


def test_neuromuscular_lag_step():
    got = step_response(first_order_lag_block("nm", 0.1, "a", "b"), "a", "b")
    np.testing.assert_allclose(got, 1 - np.exp(-T / 0.1), atol=1e-9)


def test_driver_torque_step_has_filtered_derivative_terms():
    # T = (J D^2 + B D + K) step, D = 20 s/(s + 20): D step = 20 e^-20t, D^2 step = 400 e^-20t (1 - 20 t)
    wheel = WheelConfig(J_w=0.0258, B_w=0.1114, K_w=0.4984)
    got = step_response(driver_torque_block(wheel, 20.0), "steer_desired", "torque_driver")
    e = np.exp(-20 * T)
    expected = wheel.K_w + wheel.B_w * 20 * e + wheel.J_w * 400 * e * (1 - 20 * T)
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_inverse_wheel_feedforward_step():
    # K_LoHS (J s^2 + B s + K)/(s/w + 1)^2 step: K(1 - e(1 + w t)) + B w^2 t e + J w^2 e (1 - w t), e = e^-wt
    wheel = WheelConfig(J_w=0.0258, B_w=0.1114, K_w=0.4984)
    w = 20.0
    ctrl = ControllerConfig(feedforward="inverse_wheel", ff_lowpass_rad_s=w)
    got = step_response(feedforward_block(ctrl, wheel, 0.5), "reference_steer", "torque_ff")
    e = np.exp(-w * T)
    expected = 0.5 * (wheel.K_w * (1 - e * (1 + w * T)) + wheel.B_w * w**2 * T * e + wheel.J_w * w**2 * e * (1 - w * T))
    np.testing.assert_allclose(got, expected, atol=1e-9)
    ident = step_response(feedforward_block(ControllerConfig(), wheel, 0.92), "reference_steer", "torque_ff")
    np.testing.assert_allclose(ident, 0.92)


def test_feedback_pushes_towards_the_reference():
    ctrl = ControllerConfig()
    D = feedback_block(ctrl).D[0]
    names = feedback_block(ctrl).inputs
    # car 1 m right of the reference (reference_lateral 0, lateral -1): +K_SoHF K_s = 0.12 Nm (left)
    x = dict(reference_lateral=0.0, lateral=-1.0, reference_psi=0.0, psi_L=0.0)
    assert D @ [x[n] for n in names] == pytest.approx(1.5 * 0.08)
    # car heading 1 degree right of the reference: +K_SoHF K_psi = 0.045 Nm (left)
    x = dict(reference_lateral=0.0, lateral=0.0, reference_psi=0.0, psi_L=-math.radians(1.0))
    assert D @ [x[n] for n in names] == pytest.approx(1.5 * 0.03)


def test_sharing_gains():
    ctrl = Config().controller
    s = sharing_gains(ctrl, 0.92)
    assert (s.k_co_dr, s.k_co_fdc) == pytest.approx((0.08, 1.0))
    s = sharing_gains(ctrl.model_copy(update={"sharing": "thesis"}), 0.5)
    assert (s.k_co_dr, s.k_co_fdc) == (0.37, 0.63)
