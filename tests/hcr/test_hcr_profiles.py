"""HCR profiles and the road reference (METHOD.md section 5)."""

import numpy as np
import pandas as pd
import pytest

from pipeline.hcr.config import Config
from pipeline.hcr.profiles import (
    CurveProfiles,
    Profile,
    centreline_profile,
    class_average_profile,
    curve_profiles,
    offset_path_curvature,
    parse_pair,
    personalised_profile,
    place_on_road,
    profile_grid,
    road_reference,
)
from pipeline.road.geometry import default_road
from pipeline.sim import VehicleConfig, steady_state_steering_wheel_angle

V = 22.22


def test_profile_grid_contains_curve_start_and_spans_the_window():
    grid = profile_grid(0.5, V, 5.0, 6.0)
    assert grid[0] == pytest.approx(-111.0) and grid[-1] == pytest.approx(133.0)
    assert 0.0 in grid
    assert np.allclose(np.diff(grid), 0.5)


def test_curve_profiles_resample_a_known_lateral_function_of_station():
    station = np.arange(0, 1000, 0.2222)
    lateral = 0.001 * (station - 300)  # linear: interpolation is exact
    df = pd.DataFrame({"station": station, "lateral": lateral})
    segments = pd.DataFrame({"station_start": [300.0, 900.0]})
    grid = profile_grid(0.5, V, 5.0, 6.0)
    prof = curve_profiles(df, segments, grid)
    assert np.allclose(prof[0], 0.001 * grid)
    # the second window runs past the end of the log: NaN there, values elsewhere
    beyond = 900 + grid > station[-1]
    assert np.isnan(prof[1][beyond]).all() and np.allclose(prof[1][~beyond], 0.001 * (600 + grid[~beyond]))
    # a NaN sample spoils the grid points next to it only
    lateral_nan = lateral.copy()
    lateral_nan[np.argmin(np.abs(station - 310))] = np.nan
    prof_nan = curve_profiles(pd.DataFrame({"station": station, "lateral": lateral_nan}), segments, grid)
    k = np.argmin(np.abs(station - 310))
    target = 300 + grid
    spoiled = (target > station[k - 1]) & (target < station[k + 1])  # between the NaN's neighbours
    assert 0 < spoiled.sum() <= 2
    np.testing.assert_array_equal(np.isnan(prof_nan[0]), spoiled)
    assert np.allclose(prof_nan[0][~spoiled], 0.001 * grid[~spoiled])


def profiles_table():
    """Curves of 3 drivers with known profiles; the means are known by construction."""
    grid = profile_grid(0.5, V, 5.0, 6.0)
    shape = np.sin(np.pi * (grid - grid[0]) / (grid[-1] - grid[0]))
    rows, lat = [], []

    def add(participant, direction, cls, profile, day=1, training=False):
        rows.append(dict(participant=participant, direction=direction, day=day, haptic=day != 1,
                         training=training, trial=1,
                         run_id=f"p{participant}", curve=len(rows) + 1, **{"class": cls}))
        lat.append(profile)

    # A and B are class 5 in left curves: mean of their curves = 0.3 * shape (deviations cancel)
    add("A", "left", 5, 0.3 * shape + 0.1)
    add("A", "left", 5, 0.3 * shape - 0.1)
    add("B", "left", 5, 0.3 * shape + 0.05 * shape)
    add("B", "left", 5, 0.3 * shape - 0.05 * shape)
    # ignored: an unclassified curve, a training curve, a day-2 curve, an incomplete window
    add("A", "left", 0, 9 * shape)
    add("A", "left", 5, 9 * shape, training=True)
    add("A", "left", 5, 9 * shape, day=2)
    incomplete = 9 * shape
    incomplete[:5] = np.nan
    add("B", "left", 5, incomplete)
    # C is class 3 in left curves
    add("C", "left", 3, -0.2 * shape)
    # right curves: A's own two
    add("A", "right", 3, -0.1 * shape)
    add("A", "right", 3, -0.3 * shape)
    classes = pd.DataFrame({"participant": ["A", "B", "C", "A"], "direction": ["left", "left", "left", "right"],
                            "dominant_class": [5, 5, 3, 3]})
    return CurveProfiles(pd.DataFrame(rows), grid, np.array(lat)), classes, shape


def test_class_average_reproduces_the_known_mean():
    profiles, classes, shape = profiles_table()
    avg = class_average_profile(profiles, classes, "left", 5)
    assert np.allclose(avg.lateral_m, 0.3 * shape)
    assert (avg.n_curves, avg.n_drivers) == (4, 2)
    assert np.allclose(class_average_profile(profiles, classes, "left", 3).lateral_m, -0.2 * shape)


def test_personalised_profile_is_the_mean_of_the_drivers_own_curves():
    profiles, _, shape = profiles_table()
    own = personalised_profile(profiles, "A", "right")
    assert np.allclose(own.lateral_m, -0.2 * shape) and own.n_curves == 2
    assert np.allclose(personalised_profile(profiles, "A", "left").lateral_m, 0.3 * shape)


def test_no_matching_driver_is_an_error_not_an_empty_profile():
    from pipeline.errors import PipelineError

    profiles, classes, _ = profiles_table()
    with pytest.raises(PipelineError, match="class 7"):
        class_average_profile(profiles, classes, "left", 7)


def test_parse_pair():
    assert parse_pair("R3L5") == {"right": 3, "left": 5}


def edge_profile(value_m=0.3, slope=0.004):
    """A profile that ends abruptly: large values and slopes at both window edges."""
    grid = profile_grid(0.5, V, 5.0, 6.0)
    return Profile(grid, value_m + slope * grid)


def test_road_reference_has_no_step_at_window_edges():
    road = default_road()
    cfg = Config()
    prof = edge_profile()
    step = 0.01
    station = np.arange(0, road.length_m, step)
    lat = place_on_road(prof, prof, road, station, cfg.taper_m)
    slope = np.diff(lat) / step
    a, b = prof.lateral_m[0], prof.lateral_m[-1]
    m = 0.004
    T = cfg.taper_m
    # d/dx[(l_e + m x) w(x)] <= |m| + (|l_e| + |m| T) * pi / (2 T)
    bound = abs(m) + (max(abs(a), abs(b)) + abs(m) * T) * np.pi / (2 * T)
    assert np.max(np.abs(slope)) <= bound + 1e-9
    # a plain placement would jump by the edge value within one step
    assert max(abs(a), abs(b)) / step > 100 * bound
    # the slope is continuous at the edges too: neighbouring differences differ by O(step)
    assert np.max(np.abs(np.diff(slope))) < 1e-3
    # zero outside window + taper
    s0 = road.curves["station_start"].iloc[0]
    far = station < s0 + prof.station_rel_m[0] - T
    assert np.all(lat[far] == 0)
    inside = (station > s0) & (station < s0 + 100)
    assert np.allclose(lat[inside], 0.3 + m * (station[inside] - s0), atol=1e-9)


def test_taper_longer_than_the_straight_is_an_error():
    from pipeline.errors import PipelineError

    road = default_road()
    with pytest.raises(PipelineError, match="overlap"):
        place_on_road(edge_profile(), edge_profile(), road, np.arange(0, road.length_m, 0.5), 80.0)


def test_zero_lateral_reference_follows_road_heading_and_steady_state_steer():
    # the tangent heading and the steady-state angle of METHOD.md's words (not the defaults)
    road = default_road()
    cfg = Config(reference_heading="tangent", steer_model="steady_state")
    grid = profile_grid(0.5, V, 5.0, 6.0)
    ref = road_reference(centreline_profile(grid), centreline_profile(grid), road, cfg, speed_mps=V)
    s = ref["station"].to_numpy()
    assert np.all(ref["lateral"] == 0)
    assert np.allclose(ref["psi"], road.heading(s), atol=1e-12)
    cx, cy = road.centre_xy(s)
    assert np.allclose(ref["x"], cx) and np.allclose(ref["y"], cy)
    vehicle = VehicleConfig(R_s=cfg.steering_ratio, V=V)
    assert np.allclose(ref["steer"], steady_state_steering_wheel_angle(road.curvature(s), vehicle), atol=1e-12)
    # on the arc of a left curve: R_s (L + K_us V^2) / R, closed form
    L = vehicle.l_f + vehicle.l_r
    k_us = vehicle.M / L * (vehicle.l_r / (2 * vehicle.c_f) - vehicle.l_f / (2 * vehicle.c_r))
    mid = road.curves["station_start"].iloc[0] + 60
    i = np.argmin(np.abs(s - mid))
    assert ref["steer"].iloc[i] == pytest.approx(16 * (L + k_us * V**2) / 204.0)


def test_constant_inner_offset_on_an_arc_has_the_smaller_radius():
    road = default_road()
    cfg = Config(reference_heading="tangent")
    grid = profile_grid(0.5, V, 5.0, 6.0)
    c = 0.5
    prof = Profile(grid, np.full(grid.size, c))
    ref = road_reference(prof, Profile(grid, np.full(grid.size, -c)), road, cfg, speed_mps=V)
    s = ref["station"].to_numpy()
    for row in road.curves.iloc[:2].itertuples():  # a left, then a right curve
        arc = (s > row.station_start + 45) & (s < row.station_end - 45)
        assert np.allclose(ref["path_curvature"][arc], (1 / 204) / (1 - c / 204) * (1 if row.direction == "left" else -1))
        assert np.allclose(ref["psi"][arc], road.heading(s[arc]), atol=1e-12)
    # the world position is 0.5 m left of the centreline
    x, y = road.to_world(s, ref["lateral"].to_numpy())
    assert np.allclose(ref["x"], x) and np.allclose(ref["y"], y)


def test_offset_path_curvature_matches_the_curvature_of_the_sampled_world_path():
    # independent check: curvature from x(s), y(s) by finite differences of the world path
    road = default_road()
    grid = profile_grid(0.5, V, 5.0, 6.0)
    # a 0.4 m bump over 60 m around curve start, l'' continuous (sin^4), up to ~2e-3 1/m
    bump = (grid > -30) & (grid < 30)
    prof = Profile(grid, np.where(bump, 0.4 * np.sin(np.pi * (grid + 30) / 60) ** 4, 0.0))
    for window_m in (0.0, Config().derivative_window_m):  # plain differences and the default Savitzky-Golay window
        ref = road_reference(prof, prof, road, Config(derivative_window_m=window_m, reference_heading="tangent"), speed_mps=V)
        s0 = road.curves["station_start"].iloc[0]
        sel = ((ref["station"] > s0 - 100) & (ref["station"] < s0 + 120)).to_numpy()
        x, y = ref["x"][sel].to_numpy(), ref["y"][sel].to_numpy()
        dx, dy = np.gradient(x), np.gradient(y)
        ddx, ddy = np.gradient(dx), np.gradient(dy)
        k_world = (dx * ddy - dy * ddx) / (dx**2 + dy**2) ** 1.5
        inner = slice(5, -5)
        # road curvature is 4.9e-3 1/m; the offset path differs from it by up to ~1e-3
        assert np.allclose(ref["path_curvature"].to_numpy()[sel][inner], k_world[inner], atol=1e-4)
        assert np.max(np.abs(k_world - road.curvature(ref["station"].to_numpy()[sel]))[inner]) > 5e-4
        heading_world = np.unwrap(np.arctan2(dy, dx))
        assert np.allclose(ref["psi"].to_numpy()[sel][inner], heading_world[inner], atol=1e-4)
