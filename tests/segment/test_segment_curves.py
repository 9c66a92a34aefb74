"""Curve segmentation: known curve starts of a constant-speed drive, both sources, edge cases."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hsc_test_drive import RATE_HZ, SPEED_MPS, drive_log

from pipeline.cli import main
from pipeline.road.geometry import Road, default_road
from pipeline.schema import RunMeta, write_run
from pipeline.segment import phase_slices, segment_run
from pipeline.segment.config import Config

ROOT = Path(__file__).resolve().parents[2]
ROAD = default_road()
STARTS_M = ROAD.curves["station_start"].to_numpy()
DIRECTIONS = ["left" if c == "L" else "right" for c in "LRRLRLLRLRRL"]


@pytest.fixture(scope="module")
def full_log():
    return drive_log()


def test_road_source_finds_every_curve_at_its_known_time(full_log):
    seg = segment_run(full_log, Config(source="road"), ROAD)
    t = full_log["t"].to_numpy()
    assert seg["curve"].tolist() == list(range(1, 13))
    assert seg["direction"].tolist() == DIRECTIONS
    # station = V t exactly, so the crossing of station s is at s / V
    np.testing.assert_allclose(seg["t_start"], STARTS_M / SPEED_MPS, atol=1e-9)
    np.testing.assert_allclose(seg["t_prep_start"], STARTS_M / SPEED_MPS - 5.0, atol=1e-9)
    np.testing.assert_allclose(seg["t_curve_end"], STARTS_M / SPEED_MPS + 6.0, atol=1e-9)
    # index = number of samples before the window boundary
    for col, bound in [("i_prep_start", seg["t_prep_start"]), ("i_curve_start", seg["t_start"]), ("i_curve_end", seg["t_curve_end"])]:
        expected = [(t < b).sum() for b in bound]
        assert seg[col].tolist() == expected
    assert seg["complete"].all()
    # the curve phase spans 6 s = 600 samples at 100 Hz (one more or less by phase of the grid)
    n_curve = seg["i_curve_end"] - seg["i_curve_start"]
    assert n_curve.between(599, 601).all()


def test_road_source_with_jittered_timestamps(full_log):
    log = drive_log(jitter_s=0.004, seed=3)
    t = log["t"].to_numpy()
    assert np.all(np.diff(t) > 0)
    seg = segment_run(log, Config(source="road"), ROAD)
    np.testing.assert_allclose(seg["t_start"], STARTS_M / SPEED_MPS, atol=1e-9)
    assert seg["i_curve_start"].tolist() == [(t < s / SPEED_MPS).sum() for s in STARTS_M]
    for row in seg.itertuples():
        sl = phase_slices(row)
        assert np.all(t[sl["curve"]] >= row.t_start) and np.all(t[sl["curve"]] < row.t_curve_end)
        assert np.all(t[sl["prepositioning"]] >= row.t_prep_start) and np.all(t[sl["prepositioning"]] < row.t_start)
        # the samples just outside each window are outside it
        assert t[sl["prepositioning"].start - 1] < row.t_prep_start
        assert t[sl["curve"].stop] >= row.t_curve_end


@pytest.mark.parametrize("jitter_s", [0.0, 0.004])
def test_curvature_source_agrees_with_road(jitter_s):
    log = drive_log(jitter_s=jitter_s, seed=5)
    by_road = segment_run(log, Config(source="road"), ROAD)
    by_curv = segment_run(log, Config(source="curvature"), ROAD)
    assert by_curv["curve"].tolist() == by_road["curve"].tolist()
    assert by_curv["direction"].tolist() == by_road["direction"].tolist()
    np.testing.assert_allclose(by_curv["station_start"], STARTS_M, atol=1e-6)
    np.testing.assert_allclose(by_curv["station_end"], ROAD.curves["station_end"], atol=1e-6)
    np.testing.assert_allclose(by_curv["t_start"], by_road["t_start"], atol=1e-6)
    for col in ["i_prep_start", "i_curve_start", "i_curve_end", "complete"]:
        assert by_curv[col].tolist() == by_road[col].tolist()


def test_curvature_source_without_road_numbers_curves_in_log_order(full_log):
    seg = segment_run(full_log, Config(source="curvature"))
    assert seg["curve"].tolist() == list(range(1, 13))
    np.testing.assert_allclose(seg["station_start"], STARTS_M, atol=1e-6)


def test_curvature_source_float32_and_noise():
    log = drive_log(seed=1)
    log32 = log.assign(curvature=log["curvature"].astype("float32").astype(float))
    seg32 = segment_run(log32, Config(source="curvature"), ROAD)
    np.testing.assert_allclose(seg32["station_start"], STARTS_M, atol=1e-3)
    noisy = log.assign(curvature=log["curvature"] + np.random.default_rng(2).normal(0, 2e-5, len(log)))
    seg_noisy = segment_run(noisy, Config(source="curvature"), ROAD)
    assert seg_noisy["curve"].tolist() == list(range(1, 13))
    # a least-squares line over ~160 ramp samples: start within a few centimetres
    np.testing.assert_allclose(seg_noisy["station_start"], STARTS_M, atol=0.1)


def test_threshold_onset_is_late_by_the_closed_form_distance(full_log):
    cfg = Config(source="curvature", onset="threshold", curvature_threshold=1e-4)
    seg = segment_run(full_log, cfg, ROAD)
    # on a clothoid |k| = (s - s0) / (R * L_clothoid): the threshold is crossed at thr * R * L later
    lag_m = 1e-4 * 204.0 * 40.0
    np.testing.assert_allclose(seg["station_start"], STARTS_M + lag_m, atol=1e-6)
    np.testing.assert_allclose(seg["station_end"], ROAD.curves["station_end"] - lag_m, atol=1e-6)


def test_partial_log_drops_unreached_curves_and_flags_incomplete_windows():
    t_first = 25.0  # after curve 1 starts (10.8 s); curve 2 starts at 27.6 s, its prep at 22.6 s
    t_last = STARTS_M[-1] / SPEED_MPS + 3.0  # 3 s into the last curve phase
    log = drive_log(t0_s=t_first, duration_s=t_last - t_first)
    for source in ["road", "curvature"]:
        seg = segment_run(log, Config(source=source), ROAD)
        assert seg["curve"].tolist() == list(range(2, 13)), source
        assert seg["complete"].tolist() == [False] + [True] * 9 + [False], source
        assert seg["i_prep_start"].iloc[0] == 0


def test_min_length_and_sign_on_a_synthetic_signal():
    # stations 0..1000 m at 1 m steps; a 20 m right bump (too short), a 120 m right curve,
    # a 30 m left bump, an 80 m left curve; step edges (no clothoid)
    station = np.arange(0.0, 1001.0)
    k = np.zeros_like(station)
    k[100:120] = -0.003
    k[300:420] = -0.004
    k[550:580] = 0.002
    k[700:780] = 0.005
    df = pd.DataFrame(dict(t=station / 20.0, station=station, curvature=k))
    seg = segment_run(df, Config(source="curvature", min_curve_length_m=50.0, prepositioning_s=1, curve_s=1))
    assert seg["direction"].tolist() == ["right", "left"]
    # step edge: the crossing lies halfway between the last zero and the first nonzero sample
    # (linear interpolation of |k| to the 1e-4 threshold), too few ramp samples to extrapolate
    for start_idx, end_idx, value, row in [(300, 419, 0.004, 0), (700, 779, 0.005, 1)]:
        frac = 1e-4 / value
        assert seg["station_start"].iloc[row] == pytest.approx(start_idx - 1 + frac)
        assert seg["station_end"].iloc[row] == pytest.approx(end_idx + 1 - frac)


def test_custom_road_file_curves(tmp_path):
    curves = pd.DataFrame(dict(curve=[1, 2], direction=["right", "left"], station_start=[300.0, 900.0],
                               station_end=[500.0, 1100.0], radius_m=[150.0, 300.0], clothoid_m=[30.0, 50.0]))
    road = Road(curves, length_m=1400.0)
    log = drive_log(road=road)
    by_road = segment_run(log, Config(source="road"), road)
    by_curv = segment_run(log, Config(source="curvature"), road)
    np.testing.assert_allclose(by_road["t_start"], np.array([300.0, 900.0]) / SPEED_MPS, atol=1e-9)
    np.testing.assert_allclose(by_curv["station_start"], [300.0, 900.0], atol=1e-6)
    assert by_curv["direction"].tolist() == ["right", "left"]


def test_phase_slices_accepts_series_mapping_and_namedtuple(full_log):
    seg = segment_run(full_log, Config(), ROAD)
    row = seg.iloc[3]
    expected = {"prepositioning": slice(int(row.i_prep_start), int(row.i_curve_start)),
                "curve": slice(int(row.i_curve_start), int(row.i_curve_end))}
    assert phase_slices(row) == expected
    assert phase_slices(row.to_dict()) == expected
    assert phase_slices(next(seg.iloc[3:4].itertuples())) == expected
    # 5 s of prepositioning = 500 samples (+-1 with the sampling grid's phase)
    n = expected["prepositioning"].stop - expected["prepositioning"].start
    assert abs(n - 5.0 * RATE_HZ) <= 1


def test_hsc_segment_writes_the_table_of_all_runs(tmp_path):
    runs = tmp_path / "runs"
    metas = [RunMeta(participant="7", day=1, trial=1, condition={"hcr": None, "ff": None}, group="R3L5", synthetic=True),
             RunMeta(participant="7", day=2, trial=2, condition={"hcr": "R2L1", "ff": 0.5}, group="R3L5", synthetic=True)]
    for i, meta in enumerate(metas):
        write_run(drive_log(haptic=meta.haptic, seed=i), meta, runs / f"{meta.run_id}.parquet")
    out = tmp_path / "segments.csv"
    status = main(["--params", str(ROOT / "params.yaml"), "segment", "--runs", str(runs), "--out", str(out)])
    assert status == 0
    table = pd.read_csv(out)
    assert list(table.columns[:7]) == ["run_id", "participant", "day", "hcr", "ff", "trial", "training"]
    assert len(table) == 24
    assert sorted(table["run_id"].unique()) == sorted(m.run_id for m in metas)
    haptic = table[table["day"] == 2]
    assert (haptic["hcr"] == "R2L1").all() and (haptic["ff"] == 0.5).all()
    np.testing.assert_allclose(table["t_start"], np.tile(STARTS_M / SPEED_MPS, 2), atol=1e-9)


def test_hsc_segment_without_runs_is_an_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    status = main(["--params", str(ROOT / "params.yaml"), "segment", "--runs", str(tmp_path / "empty"),
                   "--out", str(tmp_path / "s.csv")])
    assert status == 2
    assert "no canonical runs" in capsys.readouterr().err
    assert not (tmp_path / "s.csv").exists()
