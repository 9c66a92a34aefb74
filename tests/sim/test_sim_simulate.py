"""Closed-loop runs: verification of METHOD.md section 10, canonical output, errors."""

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.road.geometry import default_road
from pipeline.schema import CHANNELS
from pipeline.sim import (
    Config,
    reference_from_run,
    saleh_driver,
    scenario_duration_s,
    simulate,
    simulate_from_config,
    single_curve_road,
    dynamic_steering_wheel_angle,
    steady_state_steering_wheel_angle,
    wheel_from_config,
)
from pipeline.sim.reference import simulate_ode

CFG = Config()
ROAD = single_curve_road(CFG)
DURATION = scenario_duration_s(CFG)
WHEEL = wheel_from_config(CFG)


@pytest.fixture(scope="module")
def alone():
    return {name: simulate_from_config(CFG, ROAD, name, None, None, DURATION) for name in CFG.grid_drivers}


def test_scenario_is_1s_straight_6s_curve_3s_straight():
    assert ROAD.curves["station_start"].iloc[0] == pytest.approx(22.22)
    assert (ROAD.curves["station_end"] - ROAD.curves["station_start"]).iloc[0] / 22.22 == pytest.approx(6.0, abs=1e-3)
    assert DURATION == pytest.approx(10.0, abs=1e-3)


@pytest.mark.parametrize("hold, tol", [("foh", 1e-4), ("zoh", 5e-3)])
def test_fast_loop_equals_an_independent_solve_ivp_model(alone, hold, tol):
    # counter-curve-cutting driver sharing with the inverse-wheel feedforward, authority term on
    ctrl = CFG.controller.model_copy(update={"K_LoHS": 0.5, "feedforward": "inverse_wheel", "K_LoHA": 0.3})
    ref = reference_from_run(alone["curve_cutting"])
    fast = simulate(ROAD, saleh_driver(CFG, "counter_curve_cutting"), ref, ctrl, WHEEL, 0.01, DURATION, input_hold=hold)
    ode = simulate_ode(ROAD, CFG.driver.tunings["counter_curve_cutting"], ref, ctrl, WHEEL, 0.01, DURATION, rtol=1e-8, atol=1e-10)
    for col, scale in [("lateral", 1.0), ("steer", 1.0), ("torque_driver", 1.0), ("torque_hsc", 1.0), ("torque_fb", 1.0)]:
        assert np.max(np.abs(fast[col] - ode[col])) < tol * scale, col


def test_controller_off_follows_the_driver_alone_path(alone):
    # gains 0 under complement sharing (K_co_dr = 1 - 0): the driver-alone path of the
    # independent solve_ivp model, within 3 cm
    ctrl = CFG.controller.model_copy(update={"K_LoHS": 0.0, "K_SoHF": 0.0})
    ref = reference_from_run(alone["counter_curve_cutting"])
    run = simulate(ROAD, saleh_driver(CFG, "curve_cutting"), ref, ctrl, WHEEL, 0.01, DURATION)
    ode = simulate_ode(ROAD, CFG.driver.tunings["curve_cutting"], None, None, WHEEL, 0.01, DURATION, rtol=1e-7, atol=1e-9)
    assert np.max(np.abs(run["lateral"] - ode["lateral"])) < 0.03
    assert np.max(np.abs(ode["lateral"])) > 0.5  # the curve-cutting path is far from the centreline


@pytest.mark.parametrize("hcr", ["centreline", "curve_cutting", "counter_curve_cutting"])
def test_driver_off_with_full_support_follows_the_hcr(alone, hcr):
    ctrl = CFG.controller.model_copy(update={"K_LoHS": 1.0})
    run = simulate(ROAD, None, reference_from_run(alone[hcr]), ctrl, WHEEL, 0.01, DURATION)
    assert np.max(np.abs(run["lateral"] - alone[hcr]["lateral"])) < 0.1
    assert np.all(run["torque_driver"] == 0)


def test_driver_off_with_a_derived_hcr_follows_it_better_with_the_dynamic_steer_model(alone):
    # derived reference (lateral only): steady-state wheel angle 0.28 m off the HCR, dynamic
    # 0.155 m (centreline) / 0.169 m (counter curve cutting) (the derived heading is the path tangent, which fights the side-slip; see
    # tests/hcr/test_hcr_closed_loop.py); the default stays steady_state
    assert CFG.derived_steer_model == "steady_state"
    for hcr in ("centreline", "counter_curve_cutting"):
        ref = reference_from_run(alone[hcr], "derived")
        dev = {}
        for model in ("steady_state", "dynamic"):
            run = simulate_from_config(CFG.model_copy(update={"derived_steer_model": model}), ROAD, None, ref, 1.0, DURATION)
            dev[model] = np.max(np.abs(run["lateral"] - alone[hcr]["lateral"]))
        assert dev["dynamic"] < 0.7 * dev["steady_state"]


def test_derived_wheel_angle_of_the_dynamic_steer_model_reaches_the_feedforward():
    s = np.arange(0, ROAD.length_m, 0.5)
    ref = pd.DataFrame({"station": s, "lateral": np.zeros_like(s)})
    ctrl = CFG.controller.model_copy(update={"K_LoHS": 1.0, "K_SoHF": 0.0})
    run = simulate(ROAD, None, ref, ctrl, WHEEL, 0.01, DURATION, reference_steer_model="dynamic", reference_steer_lowpass_hz=3.0)
    expected = dynamic_steering_wheel_angle(ROAD.curvature(s), s, CFG.vehicle, 3.0)
    # identity F, K_LoHS 1: T_ff [Nm] = delta_R [rad], linearly interpolated from the 0.5 m grid
    np.testing.assert_allclose(run["torque_ff"], np.interp(run["station"], s, expected), atol=1e-12)
    with pytest.raises(PipelineError, match="unknown steer model"):
        simulate(ROAD, None, ref, ctrl, WHEEL, 0.01, DURATION, reference_steer_model="quasi")


def test_canonical_log(alone):
    run = alone["centreline"]
    assert list(run.columns) == [c for c in CHANNELS]
    np.testing.assert_allclose(run["station"], 22.22 * run["t"])
    np.testing.assert_allclose(run["curvature"], ROAD.curvature(run["station"].to_numpy()))
    station, lateral = ROAD.to_road(run["x"].to_numpy(), run["y"].to_numpy())
    np.testing.assert_allclose(lateral, run["lateral"], atol=1e-4)
    np.testing.assert_allclose(station, run["station"], atol=1e-3)
    assert np.all(np.isfinite(run.to_numpy()))
    # driver alone: the wheel is driven by the driver only, so no controller torque
    assert np.all(run[["torque_hsc", "torque_ff", "torque_fb"]].to_numpy() == 0)


def test_left_and_right_curves_of_the_full_road_mirror_each_other():
    road = default_road()
    run = simulate_from_config(CFG, road, "centreline", None, None, 4 * (240 + 133.3) / 22.22 + 1)
    c = road.curves.iloc[[1, 3]]  # R after L, and L after R: the leftovers of the curve before mirror too
    assert list(c["direction"]) == ["right", "left"]
    offsets = np.arange(-20.0, 133.3, 0.5)  # from 20 m before curve start to curve end
    lat1 = np.interp(c["station_start"].iloc[0] + offsets, run["station"], run["lateral"])
    lat2 = np.interp(c["station_start"].iloc[1] + offsets, run["station"], run["lateral"])
    assert np.max(np.abs(lat1)) > 0.1
    np.testing.assert_allclose(lat1, -lat2, atol=1e-3)


def test_reference_derivation_from_lateral_only():
    # the centreline as reference: heading 0 relative to the road, wheel angle = steady state of
    # the road curvature
    s = np.arange(0, ROAD.length_m, 0.5)
    ref = pd.DataFrame({"station": s, "lateral": np.zeros_like(s)})
    run = simulate(ROAD, None, ref, CFG.controller.model_copy(update={"K_LoHS": 1.0, "K_SoHF": 0.0}), WHEEL, 0.01, DURATION)
    expected = steady_state_steering_wheel_angle(run["curvature"].to_numpy(), CFG.vehicle)
    # identity F and K_LoHS 1: T_ff [Nm] = delta_R [rad]; exact on the arc, within the linear
    # interpolation of the 0.5 m reference grid at the clothoid ends
    on_arc = np.isclose(np.abs(run["curvature"].to_numpy()), 1 / 204).astype(float)
    arc = np.convolve(on_arc, np.ones(7), mode="same") == 7  # 3 samples (0.67 m) inside the arc ends
    assert arc.sum() > 100
    np.testing.assert_allclose(run["torque_ff"][arc], expected[arc], rtol=1e-9)
    np.testing.assert_allclose(run["torque_ff"], expected, atol=2e-3)


def test_bad_parameters_raise_clear_errors(alone):
    with pytest.raises(PipelineError, match="dt_s"):
        simulate(ROAD, None, None, None, WHEEL, -0.01, DURATION)
    with pytest.raises(PipelineError, match="unknown driver tuning 'racer'"):
        simulate_from_config(CFG, ROAD, "racer", None, None, DURATION)
    with pytest.raises(PipelineError, match="reference"):
        simulate(ROAD, None, None, CFG.controller, WHEEL, 0.01, DURATION)
    bad_ref = pd.DataFrame({"station": [0.0, 2.0, 1.0], "lateral": [0.0, 0.0, 0.0]})
    with pytest.raises(PipelineError, match="strictly increasing"):
        simulate(ROAD, None, bad_ref, CFG.controller, WHEEL, 0.01, DURATION)
    with pytest.raises(PipelineError, match="column 'lateral'"):
        simulate(ROAD, None, pd.DataFrame({"station": [0.0, 1.0, 2.0]}), CFG.controller, WHEEL, 0.01, DURATION)


def test_unstable_configuration_raises_instead_of_diverging():
    unstable = CFG.model_copy(update={"vehicle": CFG.vehicle.model_copy(update={"c_r": 5700.0})})
    with pytest.raises(PipelineError, match="diverged.*unstable closed-loop poles"):
        simulate_from_config(unstable, ROAD, "centreline", None, None, DURATION)
