"""classify + hcr stages end to end on small hand-made canonical runs."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.config import Config as ClassifyConfig
from pipeline.classify.tables import run_classify
from pipeline.experiment import DesignConfig
from pipeline.hcr.config import Config as HcrConfig
from pipeline.hcr.references import run_hcr
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import road_from_config
from pipeline.schema import RunMeta, read_run, write_run
from pipeline.segment.config import Config as SegmentConfig
from pipeline.sim.config import VehicleConfig

V = 22.22
DESIGN = DesignConfig(roles={"reference": "hcr", "gain": "ff"})
# inward-offset waypoints over the curve phase (6 s) per class
SHAPES = {3: [0.3, 0.3], 5: [-0.3, -0.3], 2: [-0.3, 0.3], 1: [-0.3, 0.3, -0.3]}


def make_run(road, classes_by_direction, off_road_curve=None, dt=0.01):
    """Lateral: the class shape in each curve phase, ramped in over the 2 s before curve start."""
    t = np.arange(0, road.length_m / V, dt)
    s = V * t
    lat = np.zeros_like(t)
    for row in road.curves.itertuples():
        sign = 1.0 if row.direction == "left" else -1.0
        w = SHAPES[classes_by_direction[row.direction]]
        t0 = row.station_start / V
        tc = t - t0
        phase = (tc >= 0) & (tc < 6)
        lat[phase] = sign * np.interp(tc[phase] / 6 * (len(w) - 1), np.arange(len(w)), w)
        ramp = (tc >= -2) & (tc < 0)
        lat[ramp] = sign * w[0] * (tc[ramp] + 2) / 2
        if off_road_curve == row.curve:
            lat[phase & (tc > 3) & (tc < 3.5)] = 3.0
    return pd.DataFrame({"t": t, "station": s, "lateral": lat, "curvature": road.curvature(s)})


@pytest.fixture()
def study(tmp_path):
    road_cfg = RoadConfig(directions="LRRL")
    road = road_from_config(road_cfg)
    runs = tmp_path / "runs"
    # participant 1: R3L5 on day 1; on day 2 under R2L1-0.5 becomes R2L5
    write_run(make_run(road, {"right": 3, "left": 5}), RunMeta("1", 1, 1), runs / "a.parquet")
    write_run(make_run(road, {"right": 3, "left": 5}, off_road_curve=1), RunMeta("1", 1, 2), runs / "b.parquet")
    write_run(make_run(road, {"right": 1, "left": 1}), RunMeta("1", 1, 0, training=True), runs / "c.parquet")
    write_run(make_run(road, {"right": 2, "left": 5}), RunMeta("1", 2, 1, condition={"hcr": "R2L1", "ff": 0.5}, group="R3L5"), runs / "d.parquet")
    # participant 2: R2L1
    write_run(make_run(road, {"right": 2, "left": 1}), RunMeta("2", 1, 1), runs / "e.parquet")
    write_run(make_run(road, {"right": 2, "left": 1}), RunMeta("2", 1, 2), runs / "f.parquet")
    write_run(make_run(road, {"right": 2, "left": 1}), RunMeta("2", 2, 1, condition={"hcr": "R2L1", "ff": 0.5}, group="curve_cutters"), runs / "g.parquet")
    return tmp_path, road, road_cfg


def test_classify_stage_tables(study):
    tmp, road, road_cfg = study
    out = tmp / "processed" / "curves.csv"
    run_classify(tmp / "runs", out, ClassifyConfig(), SegmentConfig(), road, road_cfg, design=DESIGN)
    curves = pd.read_csv(out, dtype={"participant": str})
    assert len(curves) == 7 * 4  # every curve of every run, none dropped
    off = curves[(curves["participant"] == "1") & (curves["day"] == 1) & (curves["trial"] == 2) & (curves["curve"] == 1)]
    assert off[["class", "reason"]].values.tolist() == [[0, "off_road"]]
    classes = pd.read_csv(out.with_name("driver_classes.csv"), dtype={"participant": str}).set_index(["participant", "direction"])
    assert classes.loc[("1", "left"), ["dominant_class", "n_curves", "n_unclassified"]].tolist() == [5, 3, 1]
    assert classes.loc[("1", "right"), ["dominant_class", "consistency"]].tolist() == [3, 1.0]
    labels = pd.read_csv(out.with_name("driver_labels.csv"), dtype={"participant": str}).set_index("participant")
    assert labels.loc["1", ["label", "group"]].tolist() == ["R3L5", "R3L5"]
    assert labels.loc["2", ["label", "group"]].tolist() == ["R2L1", "curve_cutters"]
    reclass = pd.read_csv(out.with_name("reclassification.csv")).set_index(["group", "direction"])
    assert reclass.loc[("R3L5", "right"), "share_kept"] == 0.0  # 3 -> 2
    assert reclass.loc[("R3L5", "left"), "share_kept"] == 1.0
    assert reclass.loc[("curve_cutters", "right"), "share_kept"] == 1.0


def test_hcr_stage_reference_files(study):
    tmp, road, road_cfg = study
    out = tmp / "processed" / "curves.csv"
    seg = SegmentConfig()
    run_classify(tmp / "runs", out, ClassifyConfig(), seg, road, road_cfg, design=DESIGN)
    result = run_hcr(out, tmp / "runs", tmp / "hcr", HcrConfig(), seg, road, road_cfg, VehicleConfig(), design=DESIGN)
    index = result["index"].set_index("file")
    assert sorted(index.index) == sorted({"centreline.parquet", "class_R4L4.parquet", "class_R3L5.parquet",
                                          "class_R2L1.parquet", "personalised_p1.parquet", "personalised_p2.parquet"})
    assert (index["status"] == "ok").all()
    assert sorted(p.name for p in (tmp / "hcr").glob("*.parquet")) == sorted(index.index)
    ref = pd.read_parquet(tmp / "hcr" / "class_R3L5.parquet")
    assert list(ref.columns[:6]) == ["station", "lateral", "x", "y", "psi", "steer"]
    # R3L5 on the left curve 1: participant 1's left curves are biased outer at -0.3 m in the
    # curve phase (the off-road curve is left out), so the class average is -0.3 there
    s0 = road.curves["station_start"].iloc[0]
    in_curve = (ref["station"] > s0 + 10) & (ref["station"] < s0 + 120)
    assert np.allclose(ref.loc[in_curve, "lateral"], -0.3, atol=1e-6)
    # right curve 2, class 3 (inner of a right curve = negative lateral)
    s1 = road.curves["station_start"].iloc[1]
    in_curve = (ref["station"] > s1 + 10) & (ref["station"] < s1 + 120)
    assert np.allclose(ref.loc[in_curve, "lateral"], -0.3, atol=1e-6)
    assert index.loc["class_R3L5.parquet", ["left_n_curves", "right_n_curves"]].tolist() == [3, 4]
    assert (pd.read_parquet(tmp / "hcr" / "class_R4L4.parquet")["lateral"] == 0).all()
    # personalised of participant 2 = their own curves: right class 2 from -0.3 to +0.3 inward
    p2 = pd.read_parquet(tmp / "hcr" / "personalised_p2.parquet")
    i = np.argmin(np.abs(p2["station"] - (s1 + 3 * V)))  # half-way through the 6 s shape
    assert p2["lateral"].iloc[i] == pytest.approx(0.0, abs=0.01)
