"""A canonical run without a channel a stage needs is one error naming the run and the channel
(the per-run stages read only their channels; a manual run has no controller torques)."""

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.metrics.phase_metrics import CONTROLLER_CHANNELS
from pipeline.schema import RunMeta, read_run_arrays, write_run


def _run(tmp_path, drop=()):
    t = np.arange(0, 20, 0.01)
    df = pd.DataFrame({"t": t, "station": 22.22 * t, "lateral": 0.1 * np.sin(t), "curvature": np.zeros_like(t),
                       "steer": np.zeros_like(t), "torque_driver": np.zeros_like(t)}).drop(columns=list(drop))
    return write_run(df, RunMeta(participant="1", day=1, trial=1), tmp_path / "p1_d1_manual_t1.parquet")


def test_missing_channel_names_the_run_and_the_channel(tmp_path):
    path = _run(tmp_path, drop=["lateral"])
    with pytest.raises(PipelineError) as err:
        read_run_arrays(path, columns=["t", "station", "lateral"])
    assert err.value.column == "lateral" and str(path) in str(err.value) and "ingest.columns" in str(err.value)


def test_optional_channels_are_left_out(tmp_path):
    path = _run(tmp_path)
    channels, meta = read_run_arrays(path, columns=["t", "steer", *CONTROLLER_CHANNELS], optional=CONTROLLER_CHANNELS)
    assert list(channels) == ["t", "steer"] and meta.participant == "1"
    np.testing.assert_array_equal(channels["t"], np.arange(0, 20, 0.01))


def test_classify_stage_names_the_run_without_lateral(tmp_path):
    from pipeline.classify.config import Config as ClassifyConfig
    from pipeline.classify.tables import classify_runs
    from pipeline.road.config import Config as RoadConfig
    from pipeline.road.geometry import road_from_config
    from pipeline.segment.config import Config as SegmentConfig

    path = _run(tmp_path, drop=["lateral"])
    road_cfg = RoadConfig()
    with pytest.raises(PipelineError) as err:
        classify_runs([path], ClassifyConfig(), SegmentConfig(), road_from_config(road_cfg), road_cfg)
    assert err.value.column == "lateral" and path.name in str(err.value)
