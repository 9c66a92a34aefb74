"""Road geometry against closed forms: curvature profile, clothoid position, station <-> world."""

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.road.config import Config
from pipeline.road.geometry import default_road, load_road, road_from_config

R, LC, ARC, STRAIGHT = 204.0, 40.0, 53.3, 240.0
ROAD = default_road()


def test_default_road_layout():
    assert ROAD.length_m == pytest.approx(13 * STRAIGHT + 12 * (2 * LC + ARC))
    c = ROAD.curves
    assert "".join(d[0].upper() for d in c["direction"]) == "LRRLRLLRLRRL"
    np.testing.assert_allclose(c["station_start"], STRAIGHT + np.arange(12) * (STRAIGHT + 2 * LC + ARC))
    np.testing.assert_allclose(c["station_end"] - c["station_start"], 2 * LC + ARC)


def test_curvature_profile_is_piecewise_linear_with_the_curve_sign():
    for row in ROAD.curves.itertuples():
        sign = 1.0 if row.direction == "left" else -1.0
        s0 = row.station_start
        assert ROAD.curvature(s0 - 1.0) == 0.0
        assert ROAD.curvature(s0 + LC / 2) == pytest.approx(sign * 0.5 / R)
        assert ROAD.curvature(s0 + LC + ARC / 2) == pytest.approx(sign / R)
        assert ROAD.curvature(row.station_end - LC / 4) == pytest.approx(sign * 0.25 / R)


def test_heading_change_over_a_curve_is_its_length_over_radius():
    turn = (LC + ARC) / R  # two half-clothoids + the arc
    c = ROAD.curves.iloc[0]
    assert ROAD.heading(c.station_end) - ROAD.heading(c.station_start) == pytest.approx(turn, rel=1e-6)
    c = ROAD.curves.iloc[1]  # right curve
    assert ROAD.heading(c.station_end) - ROAD.heading(c.station_start) == pytest.approx(-turn, rel=1e-6)


def test_clothoid_end_position_matches_the_fresnel_series():
    a2 = R * LC  # clothoid parameter A^2
    x_series = LC - LC**5 / (40 * a2**2) + LC**9 / (3456 * a2**4)
    y_series = LC**3 / (6 * a2) - LC**7 / (336 * a2**3)
    x, y = ROAD.centre_xy(STRAIGHT + LC)
    assert x == pytest.approx(STRAIGHT + x_series, abs=1e-4)
    assert y == pytest.approx(y_series, abs=1e-4)


def test_to_road_inverts_to_world():
    rng = np.random.default_rng(0)
    station = rng.uniform(0, ROAD.length_m - 1, 2000)
    lateral = rng.uniform(-1.8, 1.8, 2000)
    x, y = ROAD.to_world(station, lateral)
    s_back, l_back = ROAD.to_road(x, y)
    np.testing.assert_allclose(s_back, station, atol=1e-6)
    np.testing.assert_allclose(l_back, lateral, atol=1e-6)
    # lateral offset is a distance from the centreline, positive to the left of the heading
    cx, cy = ROAD.centre_xy(station)
    np.testing.assert_allclose(np.hypot(x - cx, y - cy), np.abs(lateral), atol=1e-9)
    psi = ROAD.heading(station)
    left = -np.sin(psi) * (x - cx) + np.cos(psi) * (y - cy)
    assert np.all(np.sign(left) == np.sign(lateral))


def test_curve_at():
    c = ROAD.curves
    s = np.array([0.0, c.station_start[0] + 1, c.station_end[0] + 1, c.station_start[11] + 5])
    assert ROAD.curve_at(s).tolist() == [0, 1, 0, 12]


def test_load_road_file(tmp_path):
    path = tmp_path / "road.csv"
    pd.DataFrame(dict(start_station=[100, 500], end_station=[250, 700], direction=["L", "right"],
                      radius=[150, 300])).to_csv(path, index=False)
    road = load_road(path, clothoid_m=30.0)
    assert road.curves["direction"].tolist() == ["left", "right"]
    assert road.curvature(175.0) == pytest.approx(1 / 150)
    assert road.curvature(600.0) == pytest.approx(-1 / 300)
    assert road.length_m == pytest.approx(700 + 250)  # one straight (the median gap) after the last curve
    road2 = road_from_config(Config(road_file=str(path), clothoid_m=30.0))
    assert road2.curvature(115.0) == pytest.approx(road.curvature(115.0)) == pytest.approx(0.5 / 150)


def test_load_road_errors_name_row_and_column(tmp_path):
    path = tmp_path / "road.csv"
    pd.DataFrame(dict(start_station=[100, 500], end_station=[250, 700], direction=["L", "up"],
                      radius=[150, 300])).to_csv(path, index=False)
    with pytest.raises(PipelineError, match=r"row 2, column 'direction'"):
        load_road(path)
    pd.DataFrame(dict(start_station=[100], direction=["L"], radius=[150])).to_csv(path, index=False)
    with pytest.raises(PipelineError, match="end_station"):
        load_road(path)
