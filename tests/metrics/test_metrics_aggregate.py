"""Aggregation per participant x condition x direction x phase, by hand."""

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.metrics.aggregate import aggregate_conditions


def curves():
    base = dict(participant="7", group="R3L5", hcr="R3L5", ff=0.5, direction="left", phase="curve",
                complete=True, conflict_definition="thesis")
    rows = [
        dict(base, day=2, training=False, trial=1, driver_torque_nm=1.0, conflict_time_pct=10.0),
        dict(base, day=2, training=False, trial=1, driver_torque_nm=2.0, conflict_time_pct=20.0),
        dict(base, day=2, training=False, trial=2, driver_torque_nm=6.0, conflict_time_pct=90.0),
        # excluded: training, day 1, incomplete
        dict(base, day=2, training=True, trial=1, driver_torque_nm=100.0, conflict_time_pct=100.0),
        dict(base, day=1, training=False, trial=1, hcr=None, ff=None, driver_torque_nm=100.0, conflict_time_pct=np.nan),
        dict(base, day=2, training=False, trial=1, complete=False, driver_torque_nm=100.0, conflict_time_pct=100.0),
        # another cell: the other phase
        dict(base, day=2, training=False, trial=1, phase="prepositioning", driver_torque_nm=3.0, conflict_time_pct=0.0),
    ]
    return pd.DataFrame(rows)


def test_median_by_hand():
    out = aggregate_conditions(curves(), "median", factors=["hcr", "ff"]).set_index("phase")
    assert out.loc["curve", "n_curves"] == 3
    assert out.loc["curve", "driver_torque_nm"] == 2.0  # median of 1, 2, 6
    assert out.loc["curve", "conflict_time_pct"] == 20.0
    assert out.loc["prepositioning", "driver_torque_nm"] == 3.0
    assert out.loc["curve", "conflict_definition"] == "thesis"


def test_mean_by_hand():
    out = aggregate_conditions(curves(), "mean", factors=["hcr", "ff"]).set_index("phase")
    assert out.loc["curve", "driver_torque_nm"] == pytest.approx(3.0)  # (1 + 2 + 6) / 3
    assert out.loc["curve", "conflict_time_pct"] == pytest.approx(40.0)


def test_no_measured_curves_is_an_error():
    c = curves()
    with pytest.raises(PipelineError, match="no measured haptic-session curves"):
        aggregate_conditions(c[c["day"] == 1], factors=["hcr", "ff"])
    with pytest.raises(PipelineError, match="median or mean"):
        aggregate_conditions(c, "mode", factors=["hcr", "ff"])
