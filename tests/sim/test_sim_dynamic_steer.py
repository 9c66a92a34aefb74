"""Dynamic (inverse-model) reference steering-wheel angle vs the bicycle model it inverts."""

import numpy as np
import pandas as pd
import pytest
from scipy.signal import ss2tf

from pipeline.errors import PipelineError
from pipeline.road.geometry import Road
from pipeline.sim import VehicleConfig, dynamic_steering_wheel_angle, path_curvature_transfer, steady_state_steering_wheel_angle
from pipeline.sim.lti import assemble, run_discrete
from pipeline.sim.vehicle import vehicle_block, vehicle_coefficients

VEHICLE = VehicleConfig()
V = VEHICLE.V
STEP_M = 0.25


def one_curve(clothoid_m=40.0, arc_m=53.3, radius_m=204.0, before_m=60.0, after_m=120.0):
    end = before_m + 2 * clothoid_m + arc_m
    return Road(pd.DataFrame([dict(curve=1, direction="left", station_start=before_m, station_end=end,
                                   radius_m=radius_m, clothoid_m=clothoid_m)]), length_m=end + after_m)


def drive_open_loop(steer, curvature, vehicle=VEHICLE, step_m=STEP_M):
    """The car alone (no driver, no controller) with the wheel angle ``steer`` on a road of
    ``curvature``: path curvature (beta' + r)/V and lateral offset from the centreline."""
    loop = assemble([vehicle_block(vehicle)], exogenous=("steer", "curvature"))
    _, y = run_discrete(loop, np.column_stack([steer, curvature]), step_m / vehicle.V, "foh")  # exact for linear inputs
    a = vehicle_coefficients(vehicle)
    beta, r = y[:, loop.outputs.index("beta")], y[:, loop.outputs.index("r")]
    beta_rate = a["a11"] * beta + a["a12"] * r + a["a15"] * steer
    return (beta_rate + r) / vehicle.V, y[:, loop.outputs.index("lateral")]


def test_transfer_matches_the_state_space_model_and_is_minimum_phase():
    a = vehicle_coefficients(VEHICLE)
    A = np.array([[a["a11"], a["a12"]], [a["a21"], a["a22"]]])
    B = np.array([[a["a15"]], [a["a25"]]])
    C = np.array([[a["a11"] / V, (a["a12"] + 1) / V]])   # (beta' + r)/V
    D = np.array([[a["a15"] / V]])
    num_ss, den_ss = ss2tf(A, B, C, D)
    num, den = path_curvature_transfer(VEHICLE)
    np.testing.assert_allclose(num / den[0], num_ss[0], rtol=1e-12)
    np.testing.assert_allclose(den / den[0], den_ss, rtol=1e-12)
    # zeros by hand: s^2 + 2 c_r l_r L/(J V) s + 2 c_r L/J = 0
    L = VEHICLE.l_f + VEHICLE.l_r
    zeros = np.roots([1.0, 2 * VEHICLE.c_r * VEHICLE.l_r * L / (VEHICLE.J * V), 2 * VEHICLE.c_r * L / VEHICLE.J])
    np.testing.assert_allclose(np.sort_complex(np.roots(num)), np.sort_complex(zeros), rtol=1e-10)
    assert np.all(zeros.real < 0)  # -5.50 +- 11.59j: minimum phase
    np.testing.assert_allclose(np.abs(zeros), np.sqrt(2 * 57000 * 2.612 / 1810), rtol=1e-12)  # 12.83 rad/s


@pytest.mark.parametrize("speed", [10.0, 22.22, 40.0])
def test_constant_curvature_gives_the_steady_state_angle(speed):
    vehicle = VEHICLE.model_copy(update={"V": speed})
    s = np.arange(0.0, 100.0, 0.5)
    kappa = np.full(s.size, -1 / 150)
    got = dynamic_steering_wheel_angle(kappa, s, vehicle)
    np.testing.assert_allclose(got, steady_state_steering_wheel_angle(kappa, vehicle), rtol=1e-10)


def test_on_a_long_clothoid_the_angle_leads_by_the_first_order_time_constant():
    # a ramp of curvature: the response of H = den/num settles to H(0) kappa + H'(0) kappa',
    # H'(0)/H(0) = den'(0)/den(0) - num'(0)/num(0), here from the state-space transfer
    a = vehicle_coefficients(VEHICLE)
    A = np.array([[a["a11"], a["a12"]], [a["a21"], a["a22"]]])
    num, den = ss2tf(A, np.array([[a["a15"]], [a["a25"]]]), np.array([[a["a11"] / V, (a["a12"] + 1) / V]]),
                     np.array([[a["a15"] / V]]))
    tau_s = den[1] / den[2] - num[0][1] / num[0][2]
    assert tau_s == pytest.approx(0.1326, abs=1e-4)
    road = one_curve(clothoid_m=600.0, arc_m=100.0)
    s = np.arange(0.0, road.length_m, STEP_M)
    kappa = road.curvature(s)
    got = dynamic_steering_wheel_angle(kappa, s, VEHICLE, lowpass_hz=None)
    mid = (s > 60 + 200) & (s < 60 + 400)  # middle of the entry clothoid, transients decayed
    kappa_rate = (1 / 204.0) / 600.0 * V
    expected = steady_state_steering_wheel_angle(kappa[mid] + tau_s * kappa_rate, VEHICLE)
    np.testing.assert_allclose(got[mid], expected, rtol=1e-6)


def test_the_car_driven_by_the_angle_reproduces_the_curvature_and_stays_on_the_path():
    road = one_curve()
    s = np.arange(0.0, road.length_m, STEP_M)
    kappa = road.curvature(s)
    path_kappa, lateral = drive_open_loop(dynamic_steering_wheel_angle(kappa, s, VEHICLE, lowpass_hz=None), kappa)
    # plain inverse: the clothoid's kinks are the only error, second order in the step
    assert np.max(np.abs(path_kappa - kappa)) < 1e-4 * kappa.max()  # 3.9e-5 measured
    assert np.max(np.abs(lateral)) < 1e-6
    # the steady-state angle, open loop, lags and the car drifts off by more than a metre
    _, lateral_ss = drive_open_loop(steady_state_steering_wheel_angle(kappa, VEHICLE), kappa)
    assert np.max(np.abs(lateral_ss)) > 1.0


def test_with_the_lowpass_the_car_drives_the_zero_phase_filtered_curvature():
    # the kernel of L(f) = 1/(1 + (f/f_c)^4) in time: h(t) = w_c/2 e^{-w_c|t|/sqrt2} sin(w_c|t|/sqrt2 + pi/4)
    road = one_curve()
    s = np.arange(0.0, road.length_m, STEP_M)
    kappa = road.curvature(s)
    f_c = 2.0
    w_c = 2 * np.pi * f_c
    dt = STEP_M / V
    n_half = int(3.0 / dt)
    t = np.arange(-n_half, n_half + 1) * dt  # the kernel has decayed by e^-27 at 3 s
    h = w_c / 2 * np.exp(-w_c * np.abs(t) / np.sqrt(2)) * np.sin(w_c * np.abs(t) / np.sqrt(2) + np.pi / 4)
    filtered = np.convolve(np.pad(kappa, n_half, mode="edge"), h * dt, mode="valid")
    path_kappa, lateral = drive_open_loop(dynamic_steering_wheel_angle(kappa, s, VEHICLE, lowpass_hz=f_c), kappa)
    assert np.max(np.abs(path_kappa - filtered)) < 1e-4 * kappa.max()  # 1.6e-5 measured
    assert np.max(np.abs(path_kappa - kappa)) < 0.03 * kappa.max()  # only the kinks are rounded
    assert np.max(np.abs(lateral)) < 1e-3


def test_non_uniform_stations_give_the_same_angle():
    road = one_curve()
    s = np.arange(0.0, road.length_m, STEP_M)
    rng = np.random.default_rng(1)
    s_irregular = np.sort(np.concatenate([s, rng.uniform(0, s[-1], 200)]))
    uniform = dynamic_steering_wheel_angle(road.curvature(s), s, VEHICLE)
    irregular = dynamic_steering_wheel_angle(road.curvature(s_irregular), s_irregular, VEHICLE)
    np.testing.assert_allclose(irregular, np.interp(s_irregular, s, uniform), atol=1e-4 * uniform.max())


def test_bad_input_is_a_pipeline_error():
    with pytest.raises(PipelineError, match="strictly increasing"):
        dynamic_steering_wheel_angle(np.zeros(3), np.array([0.0, 1.0, 1.0]), VEHICLE)
    with pytest.raises(PipelineError, match="same length"):
        dynamic_steering_wheel_angle(np.zeros(3), np.arange(4.0), VEHICLE)
    with pytest.raises(PipelineError, match="missing or infinite"):
        dynamic_steering_wheel_angle(np.array([0.0, np.nan, 0.0]), np.arange(3.0), VEHICLE)
    with pytest.raises(PipelineError, match="positive frequency"):
        dynamic_steering_wheel_angle(np.zeros(3), np.arange(3.0), VEHICLE, lowpass_hz=0.0)
