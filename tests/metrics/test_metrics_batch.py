"""Curve metrics of several runs at once (curve_metric_columns_of_runs) equal each run's own,
bit for bit: runs with and without a controller, of other sampling rates and baselines, with
phases at a run's first and last sample, and the short runs that are computed alone."""

import numpy as np
import pytest

from pipeline.metrics.config import Config
from pipeline.metrics.batch import MetricRun, curve_metric_columns, curve_metric_columns_of_runs
from pipeline.metrics.layout import phase_kinematics, phase_samples
from pipeline.metrics.driving import time_derivative
from pipeline.segment import segment_columns
from pipeline.segment.config import Config as SegmentConfig

from .synthetic_runs import known_run

SEG = SegmentConfig()


def _channels(df):
    return {c: df[c].to_numpy(dtype=float) for c in df.columns}


def _wavy(n, fs, seed, haptic=True, controller=("torque_hsc", "torque_ff", "torque_fb")):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.9, 1.1, n)) / fs  # jittered: numpy's non-uniform derivative
    ch = {"t": t, "station": 22.0 * t, "lateral": 0.4 * np.sin(t) + 0.01 * rng.normal(size=n),
          "curvature": 0.002 * np.sin(0.1 * t), "steer": np.radians(5 * np.sin(1.3 * t) + rng.normal(size=n).cumsum() * 0.05),
          "torque_driver": rng.normal(size=n)}
    if haptic:
        for name in controller:
            ch[name] = rng.normal(size=n)
    return ch


def _segments(i0, i1, i2, complete=None):
    n = len(i0)
    return {"curve": np.arange(1, n + 1), "direction": np.array(["left", "right"] * n, dtype=object)[:n],
            "complete": np.ones(n, bool) if complete is None else np.asarray(complete),
            "i_prep_start": np.asarray(i0), "i_curve_start": np.asarray(i1), "i_curve_end": np.asarray(i2)}


def _runs():
    df, road = known_run(True)
    haptic = _channels(df)
    manual = _channels(known_run(False)[0])
    wavy = _wavy(900, 50.0, 1)
    return [
        MetricRun(haptic, segment_columns(haptic, SEG, road), 1.7),
        MetricRun(manual, segment_columns(manual, SEG, road), None),  # alpha from the run itself
        # a phase at the run's first sample and one ending at its last: the one-sided derivatives
        MetricRun(wavy, _segments([0, 300, 700], [1, 400, 800], [200, 520, 900]), 2.3),
        MetricRun(_wavy(400, 100.0, 2, controller=("torque_hsc",)), _segments([5, 150], [100, 250], [140, 399]), 1.7),
        MetricRun(_wavy(2, 100.0, 3), _segments([0], [1], [2])),  # 2 samples: computed alone
        MetricRun(_wavy(300, 100.0, 4, haptic=False), _segments([300], [300], [300])),  # no phase sample: alone
        MetricRun(_wavy(500, 100.0, 5), _segments([], [], [])),  # no curve
    ]


VARIANTS = [{}, {"conflict_max_window": "run", "srr_window": "window", "conflict_torque": "time_weighted"}]


@pytest.mark.parametrize("variant", VARIANTS)
def test_runs_together_equal_each_run_alone_bit_for_bit(variant):
    cfg = Config(**variant)
    runs = _runs()
    together = curve_metric_columns_of_runs(runs, cfg, all_definitions=True)
    assert len(together) == len(runs)
    for run, (table, long) in zip(runs, together):
        alone, alone_long = curve_metric_columns(run.channels, run.segments, cfg, all_definitions=True,
                                                 entropy_alpha_deg=run.entropy_alpha_deg)
        for got, want in ((table, alone), (long, alone_long)):
            assert list(got) == list(want)
            for column in want:
                assert got[column].dtype == want[column].dtype, column
                np.testing.assert_array_equal(got[column], want[column], err_msg=column)
    haptic_table, manual_table = together[0][0], together[1][0]
    assert np.isfinite(haptic_table["conflict_time_pct"]).all() and np.isnan(manual_table["conflict_time_pct"]).all()
    assert np.isfinite(together[3][0]["hsc_torque_nm"]).all() and np.isnan(together[3][0]["feedback_torque_nm"]).all()


def test_time_derivative_of_series_laid_end_to_end_is_each_series_own():
    rng = np.random.default_rng(0)
    series = [np.cumsum(rng.uniform(0.009, 0.011, n)) for n in (3, 50, 4, 1000)]
    t = np.concatenate(series)
    starts = np.cumsum([0] + [s.size for s in series[:-1]])
    f = rng.normal(size=t.size)
    got = time_derivative(t, starts)(f)
    for s, first in zip(series, starts):
        np.testing.assert_array_equal(got[first:first + s.size], np.gradient(f[first:first + s.size], s, edge_order=2))


def test_phase_kinematics_of_runs_laid_end_to_end_are_each_runs_own():
    a, b = _wavy(600, 100.0, 7), _wavy(450, 100.0, 8)
    seg_a, seg_b = _segments([0, 300], [1, 400], [200, 600]), _segments([2, 200], [50, 300], [120, 449])
    names = ("t", "station", "lateral", "curvature")
    both = phase_kinematics(*(np.concatenate([a[c], b[c]]) for c in names),
                            phase_samples({k: np.concatenate([seg_a[k], seg_b[k]]) for k in seg_a},
                                          np.repeat([0, 600], [2, 2])),
                            run_starts=np.array([0, 600]))
    alone = [phase_kinematics(*(run[c] for c in names), phase_samples(seg)) for run, seg in ((a, seg_a), (b, seg_b))]
    for name in ("heading_error_rad", "lateral_acc_mps2", "lateral_rate_mps", "along_rate_mps", "heading_error_rate_radps"):
        np.testing.assert_array_equal(getattr(both, name), np.concatenate([getattr(k, name) for k in alone]), err_msg=name)


def test_a_bad_run_in_a_batch_is_named_by_its_file(tmp_path, monkeypatch):
    from pipeline.errors import PipelineError
    from pipeline.metrics.tables import metrics_of_runs
    from pipeline.road.geometry import default_road
    from pipeline.schema import RunMeta, write_run

    df, road = known_run(True)
    good = [write_run(df, RunMeta(participant=str(p), day=2, trial=1, condition={"hcr": "R2L1", "ff": 0.5}), tmp_path / f"{p}.parquet")
            for p in (1, 2)]
    bad = write_run(df.drop(columns=["steer"]), RunMeta(participant="3", day=2, trial=1, condition={"hcr": "R2L1", "ff": 0.5}),
                    tmp_path / "3.parquet")
    cfg = Config()
    rows = metrics_of_runs(good, cfg, SEG, road, 3.6, 1.8)
    assert [r["meta"]["participant"] for r, _ in rows] == ["1", "2"]
    with pytest.raises(PipelineError) as err:
        metrics_of_runs([*good, bad], cfg, SEG, default_road(), 3.6, 1.8)
    assert "3.parquet" in str(err.value) and "steer" in str(err.value)

    # an error of the metrics themselves (not of the read): a phase that ends before it starts
    import pipeline.segment

    segment = pipeline.segment.segment_columns

    def backwards_for_participant_2(channels, *args, **kwargs):
        out = segment(channels, *args, **kwargs)
        if channels["torque_driver"][0] == 99.0:
            out = {**out, "i_curve_end": out["i_curve_start"] - 1}
        return out

    df2 = df.copy()
    df2.loc[0, "torque_driver"] = 99.0
    odd = write_run(df2, RunMeta(participant="2", day=2, trial=1, condition={"hcr": "R2L1", "ff": 0.5}), tmp_path / "odd.parquet")
    monkeypatch.setattr(pipeline.segment, "segment_columns", backwards_for_participant_2)
    with pytest.raises(PipelineError) as err:
        metrics_of_runs([good[0], odd, good[1]], cfg, SEG, road, 3.6, 1.8)
    assert "odd.parquet" in str(err.value) and "ends before it starts" in str(err.value)


def test_runs_read_end_to_end_are_the_runs_read_alone(tmp_path):
    from pipeline.metrics.phase_metrics import CHANNELS_USED, CONTROLLER_CHANNELS
    from pipeline.metrics.batch import RunsEndToEnd
    from pipeline.schema import RunMeta, read_run_arrays, read_runs_end_to_end, write_run

    haptic, road = known_run(True)
    manual, _ = known_run(False)
    paths = [write_run(df, RunMeta(participant=str(k), day=day, trial=1, condition={"hcr": hcr, "ff": ff}), tmp_path / f"{k}.parquet")
             for k, (df, day, hcr, ff) in enumerate([(haptic, 2, "R2L1", 0.5), (manual.iloc[:3000], 1, None, None),
                                                     (haptic.iloc[:4000], 2, "R4L4", 0.92)])]
    laid, lengths, runs, metas = read_runs_end_to_end(paths, list(CHANNELS_USED), optional=CONTROLLER_CHANNELS)
    assert lengths == [len(haptic), 3000, 4000] and [m.participant for m in metas] == ["0", "1", "2"]
    for path, run, first in zip(paths, runs, np.cumsum([0, *lengths[:-1]])):
        alone, _ = read_run_arrays(path, columns=list(CHANNELS_USED), optional=CONTROLLER_CHANNELS)
        assert list(run) == list(alone)  # a manual run has no controller channels
        for name in CHANNELS_USED:
            part = laid[name][first:first + len(run["t"])]
            if name in alone:
                np.testing.assert_array_equal(run[name], alone[name])
                np.testing.assert_array_equal(part, alone[name])
            else:
                assert np.isnan(part).all()
    metric_runs = [MetricRun(run, segment_columns(run, SEG, road), 1.7) for run in runs]
    cfg = Config()
    laid_out = curve_metric_columns_of_runs(metric_runs, cfg, all_definitions=True, end_to_end=RunsEndToEnd(laid, lengths))
    copied = curve_metric_columns_of_runs(metric_runs, cfg, all_definitions=True)
    for (a, a_long), (b, b_long) in zip(laid_out, copied):
        for column in a:
            np.testing.assert_array_equal(a[column], b[column], err_msg=column)
        for column in a_long:
            np.testing.assert_array_equal(a_long[column], b_long[column], err_msg=column)
    with pytest.raises(ValueError, match="run lengths differ"):
        curve_metric_columns_of_runs(metric_runs[:2], cfg, end_to_end=RunsEndToEnd(laid, lengths))
