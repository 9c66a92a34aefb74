"""Issue 16's metrics options and new driving metrics on hand-made signals (exact values)."""

import math

import numpy as np
import pandas as pd
import pytest
import scipy.io as sio

from pipeline.classify.drivers import reclassification_by_driver
from pipeline.metrics.aggregate import aggregate_conditions, condition_runs
from pipeline.metrics.config import Config
from pipeline.metrics.phase_metrics import _phase_reversal_rates
from pipeline.metrics.batch import curve_metrics
from pipeline.metrics.driving import (
    entropy_alpha,
    lane_exceedances,
    reversal_samples,
    steering_entropies,
    steering_entropy,
    steering_prediction_errors,
    windowed_reversal_rates,
)
from pipeline.metrics.tables import baseline_entropy_alphas, compute_metrics
from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta, write_run
from pipeline.segment import segment_run
from pipeline.segment.config import Config as SegmentConfig

from .synthetic_runs import FS_HZ, known_run
from .test_metrics_driving import ROOT

SEG = SegmentConfig()


# -- conflict ---------------------------------------------------------------------------------
def test_conflict_max_window_run_takes_the_maximum_over_the_whole_run():
    df, road = known_run(True)  # T_hsc = 2 Nm, T_dr = -1 / +1 Nm alternating
    df.loc[0, "torque_hsc"] = 20.0  # outside every curve window (first window starts at 5.8 s)
    df.loc[0, "torque_fb"] = 20.0
    seg = segment_run(df, SEG, road)
    window = curve_metrics(df, seg, Config(), all_definitions=True)
    run = curve_metrics(df, seg, Config(conflict_max_window="run"), all_definitions=True)
    # window: 1 Nm > 0.1 * 2 Nm -> half the samples; run: 1 Nm < 0.1 * 20 Nm -> none
    np.testing.assert_allclose(window[0]["conflict_time_pct"], 50.0)
    np.testing.assert_allclose(run[0]["conflict_time_pct"], 0.0)
    np.testing.assert_allclose(run[0]["conflict_torque_nm"], 0.0)
    long = run[1].set_index("conflict_definition")
    # the feedback definition follows the option (max |T_fb| = 20 Nm over the run)
    np.testing.assert_allclose(long.loc["feedback", "conflict_time_pct"], 0.0)
    # the run's T_hsc outside the windows does not enter the window reading
    np.testing.assert_allclose(window[1].set_index("conflict_definition").loc["feedback", "conflict_time_pct"], 50.0)


def test_conflict_torque_time_weighted_is_the_phase_mean_of_o_times_the_difference():
    df, road = known_run(True, oppose_every=4)  # a quarter of the samples oppose, |2 - (-1)| = 3 Nm
    seg = segment_run(df, SEG, road)
    mean_in = curve_metrics(df, seg, Config())
    weighted = curve_metrics(df, seg, Config(conflict_torque="time_weighted"))
    np.testing.assert_allclose(mean_in["conflict_time_pct"], 25.0)
    np.testing.assert_allclose(mean_in["conflict_torque_nm"], 3.0)
    np.testing.assert_allclose(weighted["conflict_torque_nm"], 3.0 * 0.25)
    # not a conflict measure, the same under both: (3 + 3 * 1) / 4 ... = mean of 3 (1/4) and 1 (3/4)
    np.testing.assert_allclose(weighted["conflict_torque_all_nm"], 0.25 * 3 + 0.75 * 1)
    np.testing.assert_allclose(mean_in["conflict_torque_all_nm"], weighted["conflict_torque_all_nm"])


# -- day-2 runs ------------------------------------------------------------------------------
def _curves(trials, values, classes=None):
    n = len(trials)
    return pd.DataFrame(dict(participant="1", group="R3L5", hcr="R4L4", ff=0.5, day=2, training=False, complete=True,
                             direction="left", phase="curve", trial=trials, driver_torque_nm=values,
                             **({"class": classes} if classes is not None else {})), index=range(n))


def test_day2_runs_choose_the_first_or_the_last_trial_of_a_condition():
    c = _curves([1, 1, 2, 2, 3], [1.0, 2.0, 10.0, 20.0, 7.0])
    assert aggregate_conditions(c, "median", factors=["hcr", "ff"])["driver_torque_nm"].iloc[0] == 7.0  # 1, 2, 7, 10, 20
    assert aggregate_conditions(c, "median", day2_runs="first", factors=["hcr", "ff"])["driver_torque_nm"].iloc[0] == 1.5
    assert aggregate_conditions(c, "median", day2_runs="last", factors=["hcr", "ff"])["driver_torque_nm"].iloc[0] == 7.0
    assert aggregate_conditions(c, "mean", day2_runs="all", factors=["hcr", "ff"])["driver_torque_nm"].iloc[0] == 8.0
    assert aggregate_conditions(c, "median", day2_runs="last", factors=["hcr", "ff"])["n_curves"].iloc[0] == 1
    # per condition: another condition's trials do not decide which run of this one counts
    other = _curves([5], [100.0]).assign(hcr="R2L1")
    both = condition_runs(pd.concat([c, other], ignore_index=True), "first", ["participant", "hcr", "ff"])
    assert sorted(both["driver_torque_nm"]) == [1.0, 2.0, 100.0]


def test_reclassification_follows_day2_runs():
    c = _curves([1, 1, 2, 2, 2], [0.0] * 5, classes=[2, 2, 3, 3, 3])
    day1 = pd.DataFrame(dict(participant=["1"], direction=["left"], dominant_class=[2]))
    groups = pd.Series({"1": "R3L5"})
    pooled = reclassification_by_driver(c, day1, groups, factors=["hcr", "ff"])
    first = reclassification_by_driver(c, day1, groups, day2_runs="first", factors=["hcr", "ff"])
    last = reclassification_by_driver(c, day1, groups, day2_runs="last", factors=["hcr", "ff"])
    assert (pooled["day2_class"].iloc[0], pooled["day2_consistency"].iloc[0]) == (3, 0.6)
    assert (first["day2_class"].iloc[0], bool(first["kept"].iloc[0]), first["n_curves"].iloc[0]) == (2, True, 2)
    assert (last["day2_class"].iloc[0], bool(last["kept"].iloc[0])) == (3, False)


# -- steering reversal rate ------------------------------------------------------------------
def test_whole_run_reversals_counted_where_they_complete_by_hand():
    # no filter; with d = [0, diff(x)] the stationary points are 0 (x 0), 10 (5, a peak), 20 (1,
    # a trough) and 31.. (4, the plateau where d = 0): up at 10 (5 > 0 + 2), down at 20
    # (-1 > -5 + 2), up at 31 (4 > 1 + 2)
    x = np.concatenate([np.linspace(0, 5, 11), np.linspace(5, 1, 11)[1:], np.linspace(1, 4, 11)[1:], np.full(10, 4.0)])
    assert reversal_samples(x, 10.0, 2.0, None).tolist() == [10, 20, 31]
    rates = windowed_reversal_rates(x, 10.0, np.array([0, 15, 25, 32]), np.array([15, 10, 11, 8]), 2.0, None)
    # windows [0, 15): 1 in 1.4 s; [15, 25): 1 in 0.9 s; [25, 36): 1 in 1.0 s; [32, 40): 0
    np.testing.assert_allclose(rates, [60 / 1.4, 60 / 0.9, 60.0, 0.0])
    # the window [25, 36) alone anchors at its first sample (x 2.5): up to 4 is only 1.5 -> 0
    np.testing.assert_allclose(_phase_reversal_rates(x, np.array([25]), np.array([11]), 10.0, 2.0, None, "window"), [0.0])


@pytest.mark.parametrize("name, gap, cutoff, published", [
    ("Baseline", 3.0, 0.6, 12.0), ("VisualTask", 3.0, 0.6, 19.2), ("Baseline", 0.1, 2.0, 64.8), ("CognitiveTask", 0.1, 2.0, 132.0),
])
def test_both_srr_windows_reproduce_the_published_test_sequences(name, gap, cutoff, published):
    m = sio.loadmat(ROOT / "data/raw/srr/TestSequences.mat")
    fs = float(m["SampleRate_Hz"][0, 0])
    angle = m[f"TestSequence_CurvedRoad{name}_deg"][:, 0].astype(float)
    start, length = np.array([0]), np.array([angle.size])
    for mode in ("window", "whole_run"):  # the whole sequence as the window
        assert _phase_reversal_rates(angle, start, length, fs, gap, cutoff, mode)[0] == pytest.approx(published, abs=1e-9)


# -- lane exceedances ------------------------------------------------------------------------
def test_lane_exceedances_by_hand():
    lat = np.array([[1.0, 0.95, 0.5, -0.91, np.nan, -1.0, 0.9, 0.0],
                    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    count, duration = lane_exceedances(lat, 4.0, 3.6, 1.8)  # limit 0.9 m (exactly 0.9 does not exceed)
    assert count.tolist() == [3, 0]  # [0, 1], [3], [5]; the NaN ends a run
    np.testing.assert_allclose(duration, [4 / 4.0, 0.0])
    count, _ = lane_exceedances(np.array([0.5, 0.5]), 1.0, lane_width_m=2.0, car_width_m=1.2)  # limit 0.4 m
    assert count.tolist() == 1  # under way at the first sample: counted once


def test_lane_exceedance_columns_of_a_run():
    df, road = known_run(True)  # lateral 0.5 sin(...) never exceeds 0.9 m
    t = df["t"].to_numpy()
    df.loc[(t >= 11.0) & (t < 11.5), "lateral"] = 1.0   # curve 1 (curve phase 10.8 .. 16.8 s)
    df.loc[(t >= 12.0) & (t < 12.25), "lateral"] = -1.2
    df.loc[(t >= 7.0) & (t < 7.1), "lateral"] = 0.95    # curve 1, prepositioning
    table = curve_metrics(df, segment_run(df, SEG, road), Config()).set_index(["curve", "phase"])
    assert table.loc[(1, "curve"), "lane_exceedances"] == 2
    assert table.loc[(1, "curve"), "lane_exceedance_s"] == pytest.approx(0.75)
    assert table.loc[(1, "prepositioning"), "lane_exceedances"] == 1
    assert table.loc[(1, "prepositioning"), "lane_exceedance_s"] == pytest.approx(0.1)
    assert table.loc[(2, "curve"), "lane_exceedances"] == 0


# -- steering entropy ------------------------------------------------------------------------
def test_prediction_errors_and_alpha_by_hand():
    x = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    # theta^_n = 2.5 theta_{n-1} - 2 theta_{n-2} + 0.5 theta_{n-3}
    assert steering_prediction_errors(x, 1.0, 1.0).tolist() == [0.0, 1.0, -2.5, 2.0, -0.5]
    # resampling every round(0.15 * 100) = 15th sample
    y = np.arange(100.0) ** 2
    e = steering_prediction_errors(y, 100.0, 0.15)
    k = np.arange(0, 100, 15) ** 2.0  # 0, 225, 900, ... a parabola in n: error = 1/2 second difference = 225
    assert e.size == k.size - 3
    np.testing.assert_allclose(e, 225.0)
    # alpha: 90th percentile of |e| (linear): |e| = 1..10 -> 9.1
    assert entropy_alpha(np.arange(-10.0, 0.0) * np.array([1, -1] * 5)) == pytest.approx(9.1)


def test_steering_entropy_by_hand():
    # errors 0, 1, -2.5, 2, -0.5 with alpha 1 -> bins 4, 5, 2, 6, 4: shares 0.4, 0.2, 0.2, 0.2
    x = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    expected = -(0.4 * math.log(0.4) + 3 * 0.2 * math.log(0.2)) / math.log(9)
    assert steering_entropy(x, 1.0, alpha=1.0, interval_s=1.0) == pytest.approx(expected, abs=1e-15)
    # nine equally filled bins -> H = 1 exactly; all in one bin -> 0
    e = np.array([[-6.0, -3.0, -2.0, -0.8, 0.0, 0.8, 2.0, 3.0, 6.0], [0.1] * 9])
    np.testing.assert_allclose(steering_entropies(e, 1.0), [1.0, 0.0], atol=1e-15)
    # edges belong to the inner bin: |e| = 0.5 alpha is the middle bin, 5 alpha the (2.5, 5] bin
    assert steering_entropies(np.array([[0.5, -0.5, 5.0, -5.0]]), 1.0)[0] == pytest.approx(-(0.5 * math.log(0.5) + 2 * 0.25 * math.log(0.25)) / math.log(9))
    assert np.isnan(steering_entropies(e, float("nan"))).all() and np.isnan(steering_entropies(e, 0.0)).all()


def test_entropy_alpha_comes_from_the_participants_manual_runs(tmp_path):
    df_day2, road = known_run(True)
    df_day1, _ = known_run(False)
    t = df_day1["t"].to_numpy()
    df_day1["steer"] = np.radians(np.where((np.arange(t.size) // 15) % 2 == 0, 0.0, 3.0))  # a square wave, resampled
    p1 = write_run(df_day1, RunMeta(participant="1", day=1, trial=1), tmp_path / "d1.parquet")
    p2 = write_run(df_day2, RunMeta(participant="1", day=2, trial=1, condition={"hcr": "R4L4", "ff": 0.5}), tmp_path / "d2.parquet")
    p3 = write_run(df_day2, RunMeta(participant="2", day=2, trial=1, condition={"hcr": "R4L4", "ff": 0.5}), tmp_path / "d3.parquet")
    cfg = Config()
    # resampled: 0, 3, 0, 3, ...: theta^ = 2.5 (3) - 2 (0) + 0.5 (3) = 9 where 0 follows, and
    # 2.5 (0) - 2 (3) + 0.5 (0) = -6 where 3 follows: every |e| = 9
    alphas = baseline_entropy_alphas([p1, p2, p3], cfg)
    assert alphas == {"1": pytest.approx(9.0, abs=1e-5)}  # float32 storage of steer
    table, _ = compute_metrics([p1, p2, p3], cfg, SEG, road, 3.6, 1.8, workers=1)
    steer_deg = 10 * np.sin(2 * np.pi * 0.25 * df_day2["t"].to_numpy())
    seg = segment_run(df_day2, SEG, road)
    row = seg.iloc[0]
    errors = steering_prediction_errors(steer_deg[row.i_curve_start:row.i_curve_end], FS_HZ)
    day2 = table[(table["participant"] == "1") & (table["day"] == 2) & (table["curve"] == 1) & (table["phase"] == "curve")]
    assert day2["steering_entropy"].iloc[0] == pytest.approx(steering_entropies(errors[None, :], alphas['1'])[0], abs=1e-6)
    # participant 2 has no manual run: no baseline, no entropy
    assert table.loc[table["participant"] == "2", "steering_entropy"].isna().all()
    # own_run: every run its own alpha
    own, _ = compute_metrics([p3], Config(entropy_baseline="own_run"), SEG, road, 3.6, 1.8, workers=1)
    assert own["steering_entropy"].notna().all()


def test_every_metric_column_is_described_and_the_all_samples_torque_is_no_conflict_measure():
    from pipeline.metrics.phase_metrics import COLUMN_DESCRIPTIONS, METRIC_COLUMNS

    assert list(COLUMN_DESCRIPTIONS) == METRIC_COLUMNS
    assert "not a conflict measure" in COLUMN_DESCRIPTIONS["conflict_torque_all_nm"]
