"""Logs in a simulator's world frame with the road as a centreline polyline (issue 13, must show).

The default road is rotated + shifted (and, separately, mirrored) into a world frame, its
centreline written as a 0.5 m polyline, and day-1 logs carry only t, x, y, steer,
torque_driver in that frame. Ingest (road.centreline_file + ingest.frame) and classify must
give the classes of the canonical logs, and station / lateral within 1 mm of the canonical ones.
"""

import math

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.config import Config as ClassifyConfig
from pipeline.classify.tables import run_classify
from pipeline.ingest import ingest_manifest
from pipeline.ingest.config import Config as IngestConfig
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import default_road, road_from_config
from pipeline.schema import read_run
from pipeline.segment.config import Config as SegmentConfig

V = 22.22
ROAD = default_road()
#: per participant: lateral = A sin(2 pi s / wavelength + phase) [m]
DRIVERS = {"1": (0.4, 700.0, 0.0), "2": (0.25, 410.0, 1.0), "3": (0.6, 1300.0, 2.5)}


def canonical_log(amplitude, wavelength, phase):
    t = np.arange(0.0, ROAD.length_m / V, 0.01)
    s = V * t
    lateral = amplitude * np.sin(2 * np.pi * s / wavelength + phase)
    x, y = ROAD.to_world(s, lateral)
    curvature = ROAD.curvature(s)
    return pd.DataFrame(dict(t=t, station=s, x=x, y=y, lateral=lateral, curvature=curvature,
                             steer=42.0 * curvature, torque_driver=60.0 * curvature + 0.1 * np.sin(t)))


def to_world(x, y, rotation_deg, shift, mirror):
    """world = R(rotation) M p + shift: the inverse of ingest.frame {origin_m: shift, rotation_deg: -rotation, mirror_y}."""
    if mirror:
        y = -y
    a = math.radians(rotation_deg)
    return x * math.cos(a) - y * math.sin(a) + shift[0], x * math.sin(a) + y * math.cos(a) + shift[1]


def write_study(folder, logs, columns):
    folder.mkdir()
    (folder / "participants.csv").write_text("participant,group\n" + "".join(f"{p},R3L5\n" for p in logs))
    rows = []
    for p, df in logs.items():
        df[columns].to_csv(folder / f"p{p}.csv", index=False, float_format="%.17g")
        rows.append(f"p{p}.csv,{p},1,,,1,0\n")
    (folder / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n" + "".join(rows))
    return folder / "runs.csv"


def classes(tmp, name, runs_dir, road, road_cfg):
    curves = run_classify(runs_dir, tmp / name / "curves.csv", ClassifyConfig(), SegmentConfig(), road, road_cfg, reuse=False)["curves"]
    return curves.sort_values(["participant", "curve"])[["participant", "curve", "direction", "class", "entry_side", "transitions"]].reset_index(drop=True)


@pytest.mark.parametrize("rotation_deg, shift, mirror", [(37.0, (1234.5, -987.25), False), (0.0, (-250.0, 4000.0), True)],
                         ids=["rotated_shifted", "mirrored"])
def test_world_frame_logs_and_polyline_road_match_canonical(tmp_path, rotation_deg, shift, mirror):
    canonical = {p: canonical_log(*d) for p, d in DRIVERS.items()}
    runs_canonical = write_study(tmp_path / "canonical", canonical, ["t", "station", "lateral", "curvature", "steer", "torque_driver"])
    world = {}
    for p, df in canonical.items():
        wx, wy = to_world(df["x"].to_numpy(), df["y"].to_numpy(), rotation_deg, shift, mirror)
        world[p] = df.assign(x=wx, y=wy)
    runs_world = write_study(tmp_path / "world", world, ["t", "x", "y", "steer", "torque_driver"])
    s = np.append(np.arange(0.0, ROAD.length_m, 0.5), ROAD.length_m)
    cx, cy = ROAD.centre_xy(s)
    wx, wy = to_world(cx, cy, rotation_deg, shift, mirror)
    pd.DataFrame({"x": wx, "y": wy}).to_csv(tmp_path / "centreline.csv", index=False, float_format="%.17g")

    cfg = IngestConfig(workers=1)
    assert ingest_manifest(runs_canonical, None, tmp_path / "out_canonical", cfg, RoadConfig(), progress=False).ok
    world_cfg = IngestConfig(workers=1, frame={"origin_m": shift, "rotation_deg": -rotation_deg, "mirror_y": mirror})
    world_road_cfg = RoadConfig(centreline_file=str(tmp_path / "centreline.csv"))
    summary = ingest_manifest(runs_world, None, tmp_path / "out_world", world_cfg, world_road_cfg, progress=False)
    assert summary.ok, summary.text()

    for p, df in canonical.items():
        run, _ = read_run(tmp_path / "out_world" / f"p{p}_d1_manual_t1.parquet")
        np.testing.assert_allclose(run["station"], df["station"], atol=1e-3, rtol=0)
        np.testing.assert_allclose(run["lateral"], df["lateral"], atol=1e-3, rtol=0)  # float32: ~3e-8 m here
        np.testing.assert_allclose(run["x"], df["x"], atol=1e-6)  # the frame undoes the world transform
        assert set(_derived(tmp_path / "out_world", p)) == {"station", "lateral", "curvature", "psi"}

    road = road_from_config(world_road_cfg, world_cfg.frame)
    assert list(road.curves["direction"]) == list(ROAD.curves["direction"])  # mirroring undone, not a left-right swap
    np.testing.assert_allclose(road.curves["station_start"], ROAD.curves["station_start"], atol=0.05)
    got = classes(tmp_path, "cw", tmp_path / "out_world", road, world_road_cfg)
    want = classes(tmp_path, "cc", tmp_path / "out_canonical", ROAD, RoadConfig())
    assert len(want) == 3 * 12 and want["class"].nunique() > 1  # the comparison can fail
    pd.testing.assert_frame_equal(got, want)


def _derived(out, p):
    from pipeline.schema import read_run_meta

    return read_run_meta(out / f"p{p}_d1_manual_t1.parquet").extra["derived_channels"]


def test_psi_from_the_course_on_the_first_straight(tmp_path):
    """Without psi the heading is the course atan2(dy/dt, dx/dt); on the first straight (road
    heading 0) that is atan(d lateral / d station) of the known lateral sine."""
    df = canonical_log(0.4, 700.0, 0.0)
    df[["t", "x", "y", "steer", "torque_driver"]].to_csv(tmp_path / "log.csv", index=False, float_format="%.17g")
    from pipeline.ingest import ingest_run
    from pipeline.schema import RunMeta

    run = ingest_run(tmp_path / "log.csv", RunMeta("1", 1, 1), IngestConfig(), ROAD)
    straight = (df["station"] > 1) & (df["station"] < 239)
    expected = np.arctan(0.4 * 2 * np.pi / 700.0 * np.cos(2 * np.pi * df["station"] / 700.0))
    np.testing.assert_allclose(run["psi"][straight], expected[straight], atol=1e-6)
    assert "psi" in run.attrs["derived"]


def test_polyline_projection_is_exact_not_nearest_vertex():
    """A point between two vertices 10 m apart: station and lateral by hand."""
    from pipeline.road.geometry import Road

    xy = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 10.0]])
    road = Road(pd.DataFrame(columns=["curve", "direction", "station_start", "station_end", "radius_m", "clothoid_m"]),
                length_m=10 + math.sqrt(200), centreline_xy=xy, curvature_profile=(np.array([0.0, 1.0]), np.zeros(2)))
    station, lateral = road.to_road(np.array([3.0, 14.0, 10.0]), np.array([0.7, 2.0, -1.0]))
    # (3, 0.7): first segment, 0.7 left; (14, 2): second segment (direction (1, 1)/sqrt2), along (4 + 2)/sqrt2, (2 - 4)/sqrt2 left
    # station is arc length: each segment turns by theta = (0 + pi/4)/2 on average at its ends,
    # so its length counts 1 + theta^2/24 times (the arc of a circle over that chord)
    scale = 1 + (math.pi / 8) ** 2 / 24
    np.testing.assert_allclose(station, [3.0 * scale, (10 + 6 / math.sqrt(2)) * scale, 10.0 * scale], atol=1e-12)
    np.testing.assert_allclose(lateral, [0.7, -2 / math.sqrt(2), -1.0], atol=1e-12)
    # (10, -1) lies off the outer corner: its foot is the vertex, 1 m away; elsewhere to_world inverts to_road
    bx, by = road.to_world(station[:2], lateral[:2])
    np.testing.assert_allclose(bx, [3.0, 14.0], atol=1e-12)
    np.testing.assert_allclose(by, [0.7, 2.0], atol=1e-12)


def test_polyline_curvature_of_a_circle():
    from pipeline.road.geometry import polyline_curvature

    a = np.arange(0, 2.0, 0.5 / 200)
    _, k = polyline_curvature(np.column_stack([200 * np.sin(a), 200 * (1 - np.cos(a))]), smoothing_m=5.0)
    np.testing.assert_allclose(k, 1 / 200, rtol=1e-6)
