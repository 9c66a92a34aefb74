"""Curve metrics of canonical runs with known signals (written and read through pipeline.schema)."""

import numpy as np
import pandas as pd
import pytest

from pipeline.metrics.config import Config
from pipeline.metrics.batch import curve_metrics
from pipeline.metrics.driving import steering_reversal_rate
from pipeline.metrics.tables import run_metrics
from pipeline.road.config import Config as RoadConfig
from pipeline.schema import RunMeta, read_run, write_run
from pipeline.segment import segment_run
from pipeline.segment.config import Config as SegmentConfig

from .synthetic_runs import DIRECTIONS, FS_HZ, V_MPS, known_run, write_known_runs

CFG = Config()
SEG = SegmentConfig()


@pytest.fixture(scope="module")
def haptic_table(tmp_path_factory):
    df, road = known_run(True)
    path = write_run(df, RunMeta(participant="1", day=2, trial=1, condition={"hcr": "R2L1", "ff": 0.5}), tmp_path_factory.mktemp("r") / "a.parquet")
    df, _ = read_run(path)
    segments = segment_run(df, SEG, road)
    return df, road, segments, curve_metrics(df, segments, CFG)


def phase_times(road, curve, phase):
    """Sample times of a phase from the road geometry alone (independent of the segmenter)."""
    t_start = road.curves.loc[road.curves["curve"] == curve, "station_start"].iloc[0] / V_MPS
    t = np.arange(int(road.length_m / V_MPS * FS_HZ)) / FS_HZ
    lo, hi = (t_start - SEG.prepositioning_s, t_start) if phase == "prepositioning" else (t_start, t_start + SEG.curve_s)
    return t[(t >= lo - 1e-9) & (t < hi - 1e-9)]


def test_table_has_one_row_per_curve_and_phase(haptic_table):
    *_, table = haptic_table
    assert len(table) == 2 * len(DIRECTIONS)
    assert table[["curve", "direction", "phase"]].values.tolist() == [
        [1, "left", "prepositioning"], [1, "left", "curve"], [2, "right", "prepositioning"], [2, "right", "curve"]]
    np.testing.assert_array_equal(table["n_samples"], [500, 600, 500, 600])


def test_torque_and_conflict_values_known_by_construction(haptic_table):
    *_, table = haptic_table
    np.testing.assert_allclose(table["driver_torque_nm"], 1.0)
    np.testing.assert_allclose(table["hsc_torque_nm"], 2.0)
    np.testing.assert_allclose(table["feedforward_torque_nm"], 1.5)
    np.testing.assert_allclose(table["feedback_torque_nm"], 0.5)
    # even samples oppose T_hsc with 1 Nm > 0.1 * 2 Nm: half of each (even-length) phase
    np.testing.assert_allclose(table["conflict_time_pct"], 50.0)
    np.testing.assert_allclose(table["conflict_torque_nm"], 3.0)
    np.testing.assert_allclose(table["conflict_torque_all_nm"], 2.0)
    assert (table["conflict_definition"] == "thesis").all()


def test_weber_threshold_binds_for_a_light_driver():
    df, road = known_run(True, driver_scale=0.15)  # 0.15 Nm < 0.1 * 2 Nm
    table = curve_metrics(df, segment_run(df, SEG, road), CFG)
    np.testing.assert_allclose(table["conflict_time_pct"], 0.0)
    np.testing.assert_allclose(table["conflict_torque_nm"], 0.0)


def test_driving_metrics_against_direct_computation(haptic_table):
    df, road, segments, table = haptic_table
    for row in table.itertuples():
        t = phase_times(road, row.curve, row.phase)
        lateral = 0.5 * np.sin(2 * np.pi * 0.1 * t)
        assert row.sdlp_m == pytest.approx(np.std(lateral, ddof=1), abs=1e-6)  # float32 storage
        # srr_window: whole_run (default): every extremum of the 10 deg, 0.25 Hz sine (t = 1, 3,
        # 5, ... s) completes a reversal of the whole run; the phase counts those inside it
        extrema = np.sum((np.arange(1, 60, 2) >= t[0]) & (np.arange(1, 60, 2) <= t[-1]))
        assert row.srr_per_min == pytest.approx(extrema / ((t.size - 1) / FS_HZ) * 60)
        assert 0 < row.tlc_min_s < CFG.tlc_cap_s
    # srr_window: window: the phase alone, as the reference MATLAB code
    window_table = curve_metrics(df, segments, Config(srr_window="window"))
    for row in window_table.itertuples():
        t = phase_times(road, row.curve, row.phase)
        steer_deg = 10 * np.sin(2 * np.pi * 0.25 * t)
        assert row.srr_per_min == pytest.approx(steering_reversal_rate(steer_deg, FS_HZ, CFG.srr_gap_deg, CFG.srr_cutoff_hz))
    # curve phase covers the whole arc (at 1/204 1/m): peak lateral acceleration >= V^2 / R
    curve_rows = table[table["phase"] == "curve"]
    assert (curve_rows["lat_acc_max_mps2"] > V_MPS ** 2 / 204.0 * 0.99).all()
    prep_rows = table[table["phase"] == "prepositioning"]  # on the straight: only the sine, ~ A w^2
    np.testing.assert_allclose(prep_rows["lat_acc_max_mps2"], 0.5 * (2 * np.pi * 0.1) ** 2, rtol=0.05)


def test_day1_run_has_nan_controller_metrics_and_real_driver_metrics():
    df, road = known_run(False)
    table = curve_metrics(df, segment_run(df, SEG, road), CFG)
    np.testing.assert_allclose(table["driver_torque_nm"], 1.0)
    for col in ["hsc_torque_nm", "feedback_torque_nm", "feedforward_torque_nm", "conflict_time_pct", "conflict_torque_nm"]:
        assert table[col].isna().all(), col
    assert table["sdlp_m"].notna().all()


def test_every_definition_in_one_pass(haptic_table):
    df, road, segments, _ = haptic_table
    table, long = curve_metrics(df, segments, CFG, all_definitions=True)
    assert set(long["conflict_definition"]) == {"thesis", "appendix_e_area", "appendix_e_threshold", "feedback"}
    thesis = long[long["conflict_definition"] == "thesis"].reset_index(drop=True)
    np.testing.assert_allclose(thesis["conflict_time_pct"], table["conflict_time_pct"])
    # feedback torque 0.5 Nm has the sign of T_hsc: the same samples oppose it, |0.5 + 1| = 1.5 Nm
    fb = long[long["conflict_definition"] == "feedback"]
    np.testing.assert_allclose(fb["conflict_time_pct"], 50.0)
    np.testing.assert_allclose(fb["conflict_torque_nm"], 1.5)
    # the driver's level is constant (1 Nm), never 20 % above its prepositioning level
    thr = long[long["conflict_definition"] == "appendix_e_threshold"]
    np.testing.assert_allclose(thr.loc[thr["phase"] == "curve", "conflict_time_pct"], 0.0)
    np.testing.assert_allclose(thr.loc[thr["phase"] == "prepositioning", "conflict_time_pct"], 50.0)


def test_stage_writes_curve_and_condition_tables(tmp_path):
    conditions = [("R4L4", 0.5), ("R2L1", 0.92)]
    write_known_runs(tmp_path / "runs", {"1": "R3L5", "2": "curve_cutters"}, conditions,
                     signals_of=lambda p, hcr, ff: {"driver_scale": 1.0 if hcr == "R4L4" else 0.5})
    written = run_metrics(tmp_path / "runs", tmp_path / "curve_metrics.parquet", CFG, SEG,
                          RoadConfig(directions=DIRECTIONS), workers=1)
    curves = pd.read_parquet(written["curve_metrics"])
    assert len(curves) == 2 * (len(conditions) + 2) * 2 * len(DIRECTIONS)
    assert {"participant", "day", "hcr", "ff", "trial", "group", "run_id", "synthetic"} <= set(curves.columns)
    cond = pd.read_csv(written["condition_metrics"])
    assert len(cond) == 2 * len(conditions) * 2 * 2  # participants x conditions x directions x phases
    assert (cond["n_curves"] == 1).all()  # one measured curve per direction; training excluded
    np.testing.assert_allclose(cond.loc[cond["hcr"] == "R4L4", "driver_torque_nm"], 1.0)
    np.testing.assert_allclose(cond.loc[cond["hcr"] == "R2L1", "driver_torque_nm"], 0.5)
    np.testing.assert_allclose(cond.loc[cond["hcr"] == "R4L4", "conflict_torque_nm"], 3.0)
    np.testing.assert_allclose(cond.loc[cond["hcr"] == "R2L1", "conflict_torque_nm"], 2.5)
    assert set(cond["group"]) == {"R3L5", "curve_cutters"}
    # the all-definitions table: every curve row once per definition; under the thesis definition
    # every other sample opposes T_hsc = 2 Nm with |T_dr| >= 0.5 Nm > 0.1 * 2 Nm -> 50 % on day 2,
    # NaN on the manual day-1 runs (no controller)
    long = pd.read_parquet(written["conflict_definitions"])
    assert set(long["conflict_definition"]) == {"thesis", "appendix_e_area", "appendix_e_threshold", "feedback"}
    assert len(long) == 4 * len(curves)
    thesis = long[long["conflict_definition"] == "thesis"]
    np.testing.assert_allclose(thesis.loc[thesis["day"] == 2, "conflict_time_pct"], 50.0)
    assert thesis.loc[thesis["day"] == 1, "conflict_time_pct"].isna().all()


def test_windows_follow_the_segmentation_phase_slices(haptic_table):
    # the vectorised window layout must be exactly pipeline.segment.phase_slices, row by row
    from pipeline.metrics.layout import curve_windows
    from pipeline.segment import phase_slices

    df, _, segments, _ = haptic_table
    w = curve_windows(segments, len(df))
    for k, row in enumerate(segments.itertuples(index=False)):
        sl = phase_slices(row)
        assert w.index[k][w.prep[k]].tolist() == list(range(sl["prepositioning"].start, sl["prepositioning"].stop))
        assert w.index[k][w.curve[k]].tolist() == list(range(sl["curve"].start, sl["curve"].stop))


def test_stage_reuses_rows_of_unchanged_runs_only(tmp_path):
    # A marker value planted in the first output survives for an unchanged run (so it was
    # reused, not recomputed) and disappears for a run whose file changed.
    paths = write_known_runs(tmp_path / "runs", {"1": "R3L5"}, [("R4L4", 0.5), ("R2L1", 0.92)], training=False, day1=False)
    out = tmp_path / "curve_metrics.parquet"
    args = (tmp_path / "runs", out, CFG, SEG, RoadConfig(directions=DIRECTIONS))
    cache = tmp_path / "cache"
    run_metrics(*args, workers=1, cache_dir=cache)
    first = pd.read_parquet(out)
    first.assign(sdlp_m=-2.0).to_parquet(out)  # an edited output is never read back
    run_metrics(*args, workers=1, cache_dir=cache)
    pd.testing.assert_frame_equal(pd.read_parquet(out), first)
    kept = cache / "curve_metrics.pkl"  # the rows kept for the next call
    planted = pd.read_pickle(kept).assign(sdlp_m=-1.0)
    planted.to_pickle(kept)
    run_metrics(*args, workers=1, cache_dir=cache)
    assert (pd.read_parquet(out)["sdlp_m"] == -1.0).all()  # nothing changed: every row reused

    from pipeline.schema import read_run, write_run

    df, meta = read_run(paths[1])
    write_run(df.assign(lateral=df["lateral"] * 2), meta, paths[1])  # the second run changes
    planted.to_pickle(kept)
    run_metrics(*args, workers=1, cache_dir=cache)
    again = pd.read_parquet(out)
    changed = again["run_id"] == meta.run_id
    assert (again.loc[~changed, "sdlp_m"] == -1.0).all()
    np.testing.assert_allclose(again.loc[changed, "sdlp_m"].to_numpy(),
                               2 * first.loc[first["run_id"] == meta.run_id, "sdlp_m"].to_numpy(), rtol=1e-5)
    assert list(again["run_id"].drop_duplicates()) == list(first["run_id"].drop_duplicates())  # order kept
    run_metrics(*args, workers=1, reuse=False, cache_dir=cache)
    assert (pd.read_parquet(out)["sdlp_m"] > 0).all()
