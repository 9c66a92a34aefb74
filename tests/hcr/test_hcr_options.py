"""Issue 16's HCR options: the centreline (zero or driver model), the class-average source."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.config import Config as ClassifyConfig
from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.hcr.config import Config
from pipeline.hcr.profiles import CurveProfiles, driver_model_centreline_profile, profile_grid
from pipeline.hcr.references import build_references, day1_profiles, earlier_day1_source
from pipeline.classify.drivers import driver_classes
from pipeline.classify.tables import classify_runs
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta, write_run
from pipeline.segment.config import Config as SegmentConfig
from pipeline.sim.config import Config as SimConfig
from pipeline.sim.grid import simulation_grid

V = 22.22
GRID = profile_grid(0.5, V, 5.0, 6.0)
SEG = SegmentConfig()


def test_class4_is_centreline_has_moved_to_centreline():
    with pytest.raises(PipelineError, match=r"'hcr\.class4_is_centreline' is now 'hcr\.centreline'"):
        parse_params({"hcr": {"class4_is_centreline": True}})


def test_driver_model_centreline_is_the_sim_grids_driver_alone_path():
    # independent path: the simulation stage's own scenario (1 s straight, the 204 m curve,
    # 3 s straight) and its driver-alone centreline run, read against station from curve start
    sim = SimConfig()
    alone = simulation_grid(sim.model_copy(update={"grid_drivers": ["centreline"], "grid_hcrs": ["centreline"],
                                                   "grid_k_lohs": [0.5]})).alone["centreline"]
    curve_start = sim.pre_straight_s * V
    road = default_road("LR")
    prof = driver_model_centreline_profile(GRID, "left", road, sim)
    rel = alone["station"].to_numpy() - curve_start
    covered = (GRID >= 0) & (GRID <= rel[-1])
    np.testing.assert_allclose(prof.lateral_m[covered], np.interp(GRID[covered], rel, alone["lateral"].to_numpy()), atol=1e-9)
    # no preview: exactly on the centreline before curve start; a real offset in the curve
    assert np.all(prof.lateral_m[GRID < 0] == 0)
    assert np.max(np.abs(prof.lateral_m)) > 0.05
    right = driver_model_centreline_profile(GRID, "right", road, sim)
    np.testing.assert_allclose(right.lateral_m, -prof.lateral_m, atol=1e-12)  # mirrored


def constant_run(folder, participant, offset, day=1, trial=1):
    """A day-1 run of the LR road at V with a constant lateral offset (left positive)."""
    road = default_road("LR")
    t = np.arange(int(road.length_m / V * 100)) / 100
    station = V * t
    df = pd.DataFrame({"t": t, "station": station, "lateral": np.full(t.size, offset), "curvature": road.curvature(station),
                       "steer": np.zeros(t.size), "torque_driver": np.zeros(t.size)})
    meta = RunMeta(participant=participant, day=day, trial=trial)
    return write_run(df, meta, folder / f"{meta.run_id}.parquet")


def test_class_averages_from_a_folder_of_earlier_day1_runs(tmp_path):
    road = default_road("LR")
    earlier, current = tmp_path / "earlier", tmp_path / "current"
    earlier.mkdir(), current.mkdir()
    # a constant offset of -c: outer in the left curve (class 5), inner in the right (3): R3L5
    for participant, offset in (("a", -0.3), ("b", -0.5)):
        constant_run(earlier, participant, offset)
    now = [constant_run(current, "c", -0.2)]
    cls_cfg = ClassifyConfig()
    curves = classify_runs(now, cls_cfg, SEG, road, RoadConfig())
    profiles, _ = day1_profiles(now, curves, GRID, SEG, road)
    classes = driver_classes(curves)
    cfg = Config(class_pairs=["R3L5", "R4L4"])
    built, index = build_references(profiles, classes, cfg, road, SimConfig(), reference="hcr")
    np.testing.assert_allclose(built["class_R3L5"]["left"].lateral_m, -0.2)
    source = earlier_day1_source(earlier, GRID, SEG, cls_cfg, road, RoadConfig())
    built, index = build_references(profiles, classes, cfg, road, SimConfig(), class_source=source, reference="hcr")
    np.testing.assert_allclose(built["class_R3L5"]["left"].lateral_m, -0.4)  # mean of -0.3 and -0.5
    np.testing.assert_allclose(built["class_R3L5"]["right"].lateral_m, -0.4)
    assert index.set_index("hcr").loc["R3L5", "left_n_drivers"] == 2
    np.testing.assert_allclose(built["personalised_pc"]["left"].lateral_m, -0.2)  # always the current day 1
    np.testing.assert_array_equal(built["class_R4L4"]["left"].lateral_m, 0.0)
    with pytest.raises(PipelineError, match="earlier day-1 runs not found"):
        earlier_day1_source(tmp_path / "missing", GRID, SEG, cls_cfg, road, RoadConfig())


def test_centreline_driver_model_stands_for_every_class4_direction():
    road = default_road("LR")
    profiles = CurveProfiles(pd.DataFrame(columns=["participant", "day", "training", "class", "direction"]), GRID,
                             np.zeros((0, GRID.size)))
    built, _ = build_references(profiles, pd.DataFrame(columns=["participant", "direction", "dominant_class"]),
                                Config(class_pairs=["R4L4"], centreline="driver_model"), road, SimConfig())
    expected = driver_model_centreline_profile(GRID, "left", road, SimConfig()).lateral_m
    np.testing.assert_array_equal(built["centreline"]["left"].lateral_m, expected)
    np.testing.assert_array_equal(built["class_R4L4"]["left"].lateral_m, expected)
