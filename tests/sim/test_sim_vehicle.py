"""Vehicle model: steady-state cornering vs the analytic bicycle model, signs, stability."""

import numpy as np
import pandas as pd
import pytest

from pipeline.road.geometry import Road
from pipeline.sim import Config, VehicleConfig, simulate_from_config, steady_state_steering_wheel_angle
from pipeline.sim.lti import assemble, run_discrete
from pipeline.sim.vehicle import vehicle_block, vehicle_matrices

V = 22.22
R = 204.0


def test_steady_state_angle_by_hand():
    # By hand: L = 2.612 m; K_us = 1476/2.612 * (1.485/(2*65000) - 1.127/(2*57000)) = 8.686e-4 rad/(m/s^2)
    # delta_s = 16 * (2.612 + 8.686e-4 * 22.22^2) / 204 = 0.23850 rad (13.67 deg)
    got = steady_state_steering_wheel_angle(np.array([1 / R, -1 / R, 0.0]), VehicleConfig())
    assert got[0] == pytest.approx(0.23850, rel=1e-4)
    assert got[1] == pytest.approx(-got[0])  # a right curve needs a right (negative) angle
    assert got[2] == 0.0


def test_open_loop_constant_steer_settles_on_the_analytic_circle():
    # hold the analytic steady-state wheel angle on a straight road; the car must settle on a
    # circle of radius R: yaw rate V/R, and beta = kappa (l_r - M l_f V^2/(2 c_r L)).
    v = VehicleConfig()
    loop = assemble([vehicle_block(v)], exogenous=("steer", "curvature"))
    n = 2001
    w = np.column_stack([np.full(n, float(steady_state_steering_wheel_angle(1 / R, v))), np.zeros(n)])
    _, y = run_discrete(loop, w, 0.01)
    r_end = y[-1, loop.outputs.index("r")]
    beta_end = y[-1, loop.outputs.index("beta")]
    assert r_end == pytest.approx(V / R, rel=0.01)
    L = v.l_f + v.l_r
    assert beta_end == pytest.approx((v.l_r - v.M * v.l_f * V**2 / (2 * v.c_r * L)) / R, rel=0.01)


def test_closed_loop_cornering_on_a_long_arc_matches_the_analytic_model():
    # the centreline driver on a 1.5 km arc: once settled, yaw rate = V/R and the wheel angle is
    # the understeer-gradient angle of the car's path (curvature 1/R in steady state).
    cfg = Config()
    road = Road(pd.DataFrame([dict(curve=1, direction="left", station_start=20.0, station_end=1600.0,
                                   radius_m=R, clothoid_m=40.0)]), length_m=1700.0)
    run = simulate_from_config(cfg, road, "centreline", None, None, 40.0, extra_channels=("r",))
    late = run[(run["t"] > 30) & (run["t"] < 40)]
    assert late["r"].mean() == pytest.approx(V / R, rel=0.01)
    assert late["steer"].mean() == pytest.approx(float(steady_state_steering_wheel_angle(1 / R, cfg.vehicle)), rel=0.01)
    assert late["lateral"].std() < 1e-3  # settled


def test_thesis_typo_rear_stiffness_makes_the_car_unstable():
    A, _ = vehicle_matrices(VehicleConfig(c_r=5700.0))
    assert np.max(np.linalg.eigvals(A[:2, :2]).real) > 0
    A, _ = vehicle_matrices(VehicleConfig())
    assert np.max(np.linalg.eigvals(A[:2, :2]).real) < 0
