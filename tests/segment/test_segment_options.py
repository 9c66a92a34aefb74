"""Issue 16's segmentation options: the curve-phase start and end (exact samples)."""

import numpy as np
import pandas as pd
import pytest

from pipeline.road.geometry import default_road
from pipeline.segment.config import Config
from pipeline.segment.curves import segment_run

V = 20.0  # m/s: station = 20 t, exact at 100 Hz


def run(directions="LR"):
    road = default_road(directions)
    t = np.arange(int(road.length_m / V * 100)) / 100
    station = V * t
    return pd.DataFrame({"t": t, "station": station, "curvature": road.curvature(station)}), road


@pytest.mark.parametrize("source", ["road", "curvature"])
def test_curve_start_clothoid_or_arc(source):
    df, road = run()
    clothoid = segment_run(df, Config(source=source), road)
    arc = segment_run(df, Config(source=source, curve_start="arc_start"), road)
    # curve 1: clothoid 240 m -> 12 s; arc 240 + 40 m -> 14 s; curve 2: 613.3 m, 653.3 m
    np.testing.assert_allclose(clothoid["t_start"], [240 / V, 613.3 / V], atol=1e-6)
    np.testing.assert_allclose(arc["t_start"], [280 / V, 653.3 / V], atol=1e-6)
    np.testing.assert_allclose(arc["t_prep_start"], arc["t_start"] - 5.0)
    assert arc["i_curve_start"].tolist() == [1400, 3267]
    assert arc["i_prep_start"].tolist() == [900, 2767]
    # the curve's geometry is unchanged (the HCR profiles are placed by it)
    np.testing.assert_allclose(arc["station_start"], clothoid["station_start"], atol=1e-6)


def test_curve_window_fixed_or_to_the_curve_end():
    df, road = run()
    fixed = segment_run(df, Config(), road)
    to_end = segment_run(df, Config(curve_window="to_curve_end"), road)
    # the curve ends 133.3 m after its start: 6.665 s at 20 m/s (fixed: 6 s)
    np.testing.assert_allclose(fixed["t_curve_end"] - fixed["t_start"], 6.0)
    np.testing.assert_allclose(to_end["t_curve_end"], [373.3 / V, 746.6 / V], atol=1e-9)
    assert to_end["i_curve_end"].tolist() == [1867, 3733]  # first samples at or after 18.665 s and 37.33 s
    both = segment_run(df, Config(curve_window="to_curve_end", curve_start="arc_start"), road)
    np.testing.assert_allclose(both["t_curve_end"] - both["t_start"], (133.3 - 40) / V, atol=1e-9)


def test_a_curve_whose_end_the_log_does_not_reach_is_incomplete():
    df, road = run()
    short = df[df["station"] < 700.0]  # curve 2 ends at 746.6 m
    seg = segment_run(short, Config(curve_window="to_curve_end"), road)
    assert seg["complete"].tolist() == [True, False]
    assert seg["i_curve_end"].iloc[1] == len(short)
