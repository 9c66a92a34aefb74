"""A centreline HCR driven by the simulator's FDCA controller alone (driver off, K_LoHS = 1)."""

import math

import numpy as np
import pandas as pd
import pytest

from pipeline.hcr.config import Config
from pipeline.hcr.profiles import centreline_profile, profile_grid, road_reference
from pipeline.road.geometry import Road, default_road
from pipeline.sim.config import Config as SimConfig
from pipeline.sim.scenario import simulate_from_config
from pipeline.sim.vehicle import steady_state_sideslip, steady_state_steering_wheel_angle

V = 22.22
GRID = profile_grid(0.5, V, 5.0, 6.0)
# (wheel set, feedforward): the simulation's defaults and the synthetic experiment's (pipeline.synth)
SETUPS = {"sim_defaults": ("thesis_simulation", "identity"), "synth_defaults": ("experiment", "inverse_wheel")}


DEFAULT_HEADING, DEFAULT_STEER_MODEL = Config().reference_heading, Config().steer_model


def centreline_reference(road, heading=DEFAULT_HEADING, steer_model=DEFAULT_STEER_MODEL):
    return road_reference(centreline_profile(GRID), centreline_profile(GRID), road,
                          Config(reference_heading=heading, steer_model=steer_model), vehicle=SimConfig().vehicle, speed_mps=V)


def drive_centreline(road, heading=DEFAULT_HEADING, steer_model=DEFAULT_STEER_MODEL, setup="sim_defaults", duration_s=None):
    wheel, feedforward = SETUPS[setup]
    sim = SimConfig(wheel=wheel)
    sim = sim.model_copy(update={"controller": sim.controller.model_copy(update={"feedforward": feedforward})})
    ref = centreline_reference(road, heading, steer_model)
    return ref, simulate_from_config(sim, road, None, ref, 1.0, duration_s or road.length_m / V - 1)


def max_deviation_m(road, heading, steer_model, setup="sim_defaults"):
    return float(np.max(np.abs(drive_centreline(road, heading, steer_model, setup)[1]["lateral"])))


def test_yaw_heading_is_tangent_minus_steady_state_sideslip():
    road = default_road("L")
    ref_t = centreline_reference(road, "tangent")
    ref_y = centreline_reference(road, "yaw")
    beta = steady_state_sideslip(road.curvature(ref_t["station"].to_numpy()), SimConfig().vehicle)
    assert np.allclose(ref_y["psi"], ref_t["psi"] - beta)


def test_defaults_are_dynamic_steer_and_yaw_heading():
    # issue 16: a reference the controller cannot follow within 0.1 m is not a usable reference
    assert (Config().steer_model, Config().reference_heading) == ("dynamic", "yaw")


def test_dynamic_steer_leads_the_steady_state_angle_in_the_clothoids():
    road = default_road("L")
    steady = centreline_reference(road, steer_model="steady_state")
    np.testing.assert_allclose(steady["steer"], steady_state_steering_wheel_angle(steady["path_curvature"], SimConfig().vehicle))
    dynamic = centreline_reference(road, steer_model="dynamic")
    np.testing.assert_array_equal(dynamic["steer"], centreline_reference(road)["steer"])  # the default
    s = dynamic["station"].to_numpy()
    curve = road.curves.iloc[0]
    arc_middle = (s > curve.station_start + curve.clothoid_m + 20) & (s < curve.station_end - curve.clothoid_m - 20)
    np.testing.assert_allclose(dynamic["steer"][arc_middle], steady["steer"][arc_middle], rtol=1e-3)
    entry = (s > curve.station_start + 10) & (s < curve.station_start + curve.clothoid_m - 10)
    lead = (dynamic["steer"] - steady["steer"]).to_numpy()[entry]
    # on the clothoid the lead is the steady-state angle's rate times 0.133 s (see tests/sim)
    rate = float(steady_state_steering_wheel_angle(1 / curve.radius_m, SimConfig().vehicle)) / (curve.clothoid_m / V)
    np.testing.assert_allclose(lead, 0.1326 * rate, rtol=0.05)
    for col in ("station", "lateral", "x", "y", "psi", "path_curvature"):
        np.testing.assert_array_equal(dynamic[col], steady[col])


@pytest.mark.parametrize("setup", list(SETUPS))
def test_centreline_hcr_of_the_default_hcr_section_driven_by_the_controller_alone_stays_within_10_cm(setup):
    # the acceptance test of the defaults (dynamic steer, yaw heading; see the tangent test below).
    # measured: sim defaults 0.024 m (steady-state angle 0.177 m), synth defaults 0.052 m (0.132 m)
    road = default_road("LR")
    default = max_deviation_m(road, DEFAULT_HEADING, DEFAULT_STEER_MODEL, setup)
    assert default == pytest.approx(max_deviation_m(road, "yaw", "dynamic", setup), abs=0)
    steady = max_deviation_m(road, "yaw", "steady_state", setup)
    assert default <= 0.1
    assert default <= 0.5 * steady
    # the old defaults (steady state, tangent) do not meet it: 0.249 m with the sim's wheel
    if setup == "sim_defaults":
        assert max_deviation_m(road, "tangent", "steady_state", setup) > 0.2


def test_with_the_tangent_heading_the_dynamic_steer_helps_but_the_heading_feedback_pulls_the_car_out():
    # measured on the LR road: 0.249 m (steady state) -> 0.152 m (dynamic)
    road = default_road("LR")
    assert max_deviation_m(road, "tangent", "dynamic") < 0.7 * max_deviation_m(road, "tangent", "steady_state")
    # why: on an arc the car holding the path yaws by -beta_ss relative to its tangent, so a
    # tangent reference leaves a heading error beta_ss that the feedback turns into a torque;
    # in steady state (wheel angle = feedforward) the lateral feedback must cancel it:
    # K_s (0 - lateral) + K_psi[per rad] beta_ss = 0  ->  lateral = K_psi beta_ss / K_s
    long_arc = Road(pd.DataFrame([dict(curve=1, direction="left", station_start=150.0, station_end=1150.0,
                                       radius_m=204.0, clothoid_m=40.0)]), length_m=1300.0)
    ctrl = SimConfig().controller
    beta_ss = float(steady_state_sideslip(1 / 204.0, SimConfig().vehicle))
    expected = ctrl.K_psi_per_deg * 180 / math.pi * beta_ss / ctrl.K_s  # -0.134 m (outside)
    for heading, settled in (("tangent", expected), ("yaw", 0.0)):
        _, run = drive_centreline(long_arc, heading, "dynamic", duration_s=1100 / V)
        s, lat = run["station"].to_numpy(), run["lateral"].to_numpy()
        assert lat[(s > 900) & (s < 1050)] == pytest.approx(settled, abs=1e-6)


def test_centreline_hcr_driven_by_the_controller_alone_returns_to_the_centre_on_straights():
    road = default_road("LR")
    for heading in ("tangent", "yaw"):
        _, run = drive_centreline(road, heading, "steady_state")
        s, lat = run["station"].to_numpy(), run["lateral"].to_numpy()
        # before the first curve the car is exactly on the centreline
        assert np.all(lat[s < road.curves["station_start"].iloc[0]] == 0)
        # 150 m after each curve (7 s) it is back within 5 cm; it never leaves the lane half
        for end in road.curves["station_end"]:
            after = (s > end + 150) & (s < end + 200)
            assert np.max(np.abs(lat[after])) < 0.05
        assert np.max(np.abs(lat)) < 0.3
