"""The 7-class rules of METHOD.md section 4 on hand-made lateral profiles."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.rules import (
    band_states,
    classify_curve,
    classify_run,
    off_road_limit_m,
    side_sequence,
)
from pipeline.classify.config import Config
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import default_road
from pipeline.segment import segment_run
from pipeline.segment.config import Config as SegmentConfig

BAND = 0.1


def profile(waypoints_inward_m, n=601):
    """Piecewise-linear inward offset through the waypoints, sampled at n points."""
    w = np.asarray(waypoints_inward_m, dtype=float)
    return np.interp(np.linspace(0, w.size - 1, n), np.arange(w.size), w)


def lateral(inward_m, direction):
    # inner side of a left curve is lateral > 0, of a right curve lateral < 0
    return inward_m if direction == "left" else -inward_m


# (waypoints of the inward offset, entry side, transitions, class) -- designed by hand
CLASS_CASES = [
    ([-0.3, -0.2, 0.0, 0.3, 0.0, -0.3], "outer", 2, 1),
    ([-0.3, 0.0, 0.3], "outer", 1, 2),
    ([0.3, 0.2, 0.4], "inner", 0, 3),
    ([0.0, 0.05, -0.05, 0.08], "band", 0, 4),
    ([-0.3, -0.4, -0.2], "outer", 0, 5),
    ([0.3, 0.0, -0.3], "inner", 1, 6),
    ([0.3, -0.3, 0.3], "inner", 2, 7),
]


@pytest.mark.parametrize("direction", ["left", "right"])
@pytest.mark.parametrize("waypoints,entry,transitions,cls", CLASS_CASES)
def test_each_class_left_and_right_mirrored(waypoints, entry, transitions, cls, direction):
    got = classify_curve(lateral(profile(waypoints), direction), direction, BAND, 0.01)
    assert (got.entry_side, got.transitions, got.cls) == (entry, transitions, cls)


def test_mirrored_profile_of_a_left_cutting_curve_is_counter_cutting_on_a_right_curve():
    # the same lateral trace: outside -> inside of a left curve is inside -> outside of a right one
    lat = profile([-0.3, 0.0, 0.3])
    assert classify_curve(lat, "left", BAND).cls == 2
    assert classify_curve(lat, "right", BAND).cls == 6


def test_dip_into_band_and_back_to_the_same_side_is_no_transition():
    got = classify_curve(profile([-0.3, -0.05, -0.3, -0.02, -0.3]), "left", BAND, 0.01)
    assert (got.entry_side, got.transitions, got.cls) == ("outer", 0, 5)


def test_inside_band_at_curve_start_takes_the_side_it_first_leaves_to():
    got = classify_curve(profile([0.0, -0.3, 0.3]), "left", BAND, 0.01)
    assert (got.entry_side, got.transitions, got.cls, got.reason) == ("outer", 1, 2, "entry_from_band")
    got = classify_curve(profile([0.0, 0.3, 0.2]), "left", BAND, 0.01)
    assert (got.entry_side, got.transitions, got.cls, got.reason) == ("inner", 0, 3, "entry_from_band")


def test_three_transitions_is_severe():
    got = classify_curve(profile([-0.3, 0.3, -0.3, 0.3]), "right", BAND)
    # inward [-0.3, 0.3, -0.3, 0.3] as lateral of a right curve: enters on the inner side
    assert (got.entry_side, got.transitions, got.cls) == ("inner", 3, 7)
    got = classify_curve(lateral(profile([-0.3, 0.3, -0.3, 0.3]), "right"), "right", BAND)
    assert (got.entry_side, got.transitions, got.cls) == ("outer", 3, 1)


def test_schmitt_trigger_states_by_hand():
    u = np.array([0.0, 0.104, 0.106, 0.098, 0.094, 0.098, -0.104, -0.2, -0.096, -0.094])
    # thresholds 0.105 (leave band) and 0.095 (return to band)
    expected = [0, 0, 1, 1, 0, 0, 0, -1, -1, 0]
    assert band_states(u, 0.1, 0.01).tolist() == expected
    # plain thresholds without hysteresis
    assert band_states(u, 0.1, 0.0).tolist() == [0, 1, 1, 0, 0, 0, -1, -1, 0, 0]
    assert side_sequence(np.array([0, 1, 1, 0, 1, -1, 0, -1, 1])).tolist() == [1, -1, 1]


def test_millimetre_noise_at_the_band_edge_makes_no_spurious_side_visits():
    rng = np.random.default_rng(7)
    n = 601
    # noise-free: sits exactly on the outer band edge (inside the band), then crosses to the inner side
    clean = np.concatenate([np.full(300, -BAND), np.linspace(-BAND, 0.3, 301)])
    noisy = clean + rng.uniform(-0.003, 0.003, n)
    clean_class = classify_curve(clean, "left", BAND, 0.0)
    assert (clean_class.entry_side, clean_class.cls) == ("inner", 3)
    assert classify_curve(noisy, "left", BAND, 0.01).cls == clean_class.cls
    # without hysteresis the noise creates outer visits: the failure the hysteresis prevents
    assert classify_curve(noisy, "left", BAND, 0.0).cls == 2
    # a car riding the edge of its side for the whole curve does not flicker into class changes
    edge = np.full(n, 0.1) + rng.uniform(-0.003, 0.003, n)
    assert classify_curve(edge, "left", BAND, 0.01).cls == 4
    crossing = np.concatenate([np.full(200, -0.3), np.linspace(-0.3, 0.3, 200), np.full(201, 0.3)])
    crossing_noisy = crossing + rng.uniform(-0.003, 0.003, n)
    got = classify_curve(crossing_noisy, "left", BAND, 0.01)
    assert (got.transitions, got.cls) == (1, 2)


def test_lead_in_state_decides_the_entry_side_under_edge_noise():
    # coming from the inner side, at curve start just inside the band edge (0.098 > 0.095)
    lead = np.linspace(0.3, 0.098, 100)
    curve = np.concatenate([np.full(50, 0.098), np.linspace(0.098, -0.3, 551)])
    with_lead = classify_curve(curve, "left", BAND, 0.01, lead_in_lateral_m=lead)
    assert (with_lead.entry_side, with_lead.transitions, with_lead.cls) == ("inner", 1, 6)
    # from the curve-start sample alone it is in the band and first leaves to the outer side
    alone = classify_curve(curve, "left", BAND, 0.01)
    assert (alone.entry_side, alone.cls, alone.reason) == ("outer", 5, "entry_from_band")
    # a NaN in the lead-in only shortens it
    lead_nan = lead.copy()
    lead_nan[10] = np.nan
    assert classify_curve(curve, "left", BAND, 0.01, lead_in_lateral_m=lead_nan).cls == 6


def test_unclassified_curves_have_a_reason():
    lat = profile([-0.3, 0.0, 0.3])
    gap = lat.copy()
    gap[100:120] = np.nan
    assert classify_curve(gap, "left", BAND) == ("none", -1, 0, "nan_samples")
    t = np.arange(lat.size) * 0.01
    t_gap = t.copy()
    t_gap[300:] += 0.5
    assert classify_curve(lat, "left", BAND, t_s=t_gap, max_sample_gap_s=0.05).reason == "time_gap"
    assert classify_curve(lat, "left", BAND, t_s=t, max_sample_gap_s=0.05).cls == 2
    limit = off_road_limit_m(RoadConfig(), Config())
    assert limit == pytest.approx(3.6 / 2 + 0.5 * 1.8)
    off = profile([-0.3, -2.8, 0.3])
    assert classify_curve(off, "left", BAND, off_road_limit_m=limit) == ("none", -1, 0, "off_road")
    assert classify_curve(profile([-0.3, -2.6, 0.3]), "left", BAND, off_road_limit_m=limit).cls == 2
    assert classify_curve(lat, "left", BAND, complete=False).reason == "incomplete_window"
    assert classify_curve(np.zeros(0), "left", BAND).reason == "no_samples"


def test_config_rejects_hysteresis_wider_than_the_band():
    with pytest.raises(ValueError):
        Config(band_m=0.1, hysteresis_m=0.25)


def test_classify_run_on_a_simulated_drive_of_the_default_road():
    road = default_road()
    seg_cfg = SegmentConfig()
    v, dt = 22.22, 0.01
    t = np.arange(0, road.length_m / v, dt)
    station = v * t
    lat = np.zeros_like(t)
    # per curve an inward profile over its curve phase, classes chosen by hand
    plan = [CLASS_CASES[i % 7] for i in range(12)]
    for (waypoints, _, _, _), row in zip(plan, road.curves.itertuples()):
        t0 = row.station_start / v
        inside = (t >= t0) & (t < t0 + seg_cfg.curve_s)
        shape = np.interp((t[inside] - t0) / seg_cfg.curve_s * (len(waypoints) - 1),
                          np.arange(len(waypoints)), waypoints)
        lat[inside] = lateral(shape, row.direction)
    df = pd.DataFrame({"t": t, "station": station, "lateral": lat})
    segments = segment_run(df, seg_cfg, road)
    cfg = Config(lead_in_s=0.0)
    out = classify_run(df, segments, cfg, off_road_limit=2.7)
    assert out["class"].tolist() == [case[3] for case in plan]
    assert out["direction"].tolist() == road.curves["direction"].tolist()
    # a log cut inside the 12th curve: that curve is unclassified, not dropped
    cut = df[df["station"] < road.curves["station_start"].iloc[-1] + 50]
    out_cut = classify_run(cut, segment_run(cut, seg_cfg, road), cfg, 2.7)
    assert len(out_cut) == 12
    assert (out_cut["class"].iloc[-1], out_cut["reason"].iloc[-1]) == (0, "incomplete_window")
