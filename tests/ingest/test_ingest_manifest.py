"""Manifest checks, road-derived channels, and `hsc ingest` end to end with good and bad runs."""

import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pipeline.cli import main
from pipeline.errors import PipelineError
from pipeline.ingest import ingest_manifest, ingest_run, read_manifest
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta, read_run

from .conftest import SHORT_ROAD_DIRECTIONS, LAB, lab_config, to_lab, write_csv_log, write_mat5_log, write_parquet_log

ROAD = default_road(SHORT_ROAD_DIRECTIONS)
RUN_HEADER = "file,participant,day,hcr,ff,trial,training\n"


def test_station_lateral_curvature_derived_from_xy(short_log, tmp_path):
    path = write_csv_log(to_lab(short_log.drop(columns=["station", "lateral", "curvature"])), tmp_path / "xy.csv")
    df = ingest_run(path, RunMeta(participant="1", day=1, trial=1), lab_config(), ROAD)
    assert sorted(df.attrs["derived"]) == ["curvature", "lateral", "station"]
    np.testing.assert_allclose(df["station"], short_log["station"], atol=1e-6)
    np.testing.assert_allclose(df["lateral"], short_log["lateral"], atol=1e-6)
    np.testing.assert_allclose(df["curvature"], short_log["curvature"], atol=1e-9)


def test_curvature_derived_from_logged_station(short_log, tmp_path):
    path = write_csv_log(to_lab(short_log.drop(columns=["curvature", "x", "y"])), tmp_path / "s.csv")
    df = ingest_run(path, RunMeta(participant="1", day=1, trial=1), lab_config(), ROAD)
    assert df.attrs["derived"] == ["curvature"]
    # closed form on the first clothoid: |k| = (s - 240) / (204 * 40)
    on_clothoid = (df["station"] > 240) & (df["station"] < 280)
    np.testing.assert_allclose(df["curvature"][on_clothoid], (df["station"][on_clothoid] - 240) / (204 * 40), rtol=1e-9)


def _manifest(tmp_path, rows, participants="participant,group,manual_class\n1,R3L5,R3L5\n2,curve_cutters,R2L1\n"):
    (tmp_path / "participants.csv").write_text(participants)
    runs = tmp_path / "runs.csv"
    runs.write_text(RUN_HEADER + "".join(r + "\n" for r in rows))
    return runs


def test_manifest_row_errors(tmp_path):
    (tmp_path / "logs").mkdir()
    for name in ["a.csv", "b.csv", "c.csv", "d.csv", "e.csv"]:
        (tmp_path / "logs" / name).write_text("t\n0\n")
    runs = _manifest(tmp_path, [
        "logs/a.csv,1,1,,,1,0",              # fine
        "logs/missing.csv,1,1,,,2,0",        # file missing
        "logs/b.csv,1,2,R2L1,0.5,1,0",       # duplicated ...
        "logs/c.csv,1,2,R2L1,0.5,1,false",   # ... same run
        "logs/d.csv,9,1,,,1,0",              # unknown participant
        "logs/e.csv,2,3,,,1,0",              # bad day
        "logs/e.csv,2,2,R4L4,1.5,1,0",       # bad ff
        "logs/e.csv,2,2,R4L4,,1,0",          # hcr without ff
        "logs/e.csv,2,1,R4L4,0.5,1,0",       # haptic on day 1
    ])
    result = read_manifest(runs)
    assert result[0].error is None and result[0].meta.group == "R3L5" and result[0].meta.extra == {"manual_class": "R3L5"}
    expected = {2: ("file", "not found"), 3: (None, r"duplicated run .* also in row\(s\) \[4\]"),
                4: (None, r"also in row\(s\) \[3\]"), 5: ("participant", "'9' is not in participants.csv"),
                6: ("day", "day '3'"), 7: ("ff", "'1.5' is not a level of ff"), 8: ("ff", "'' is not a level of ff"),
                9: ("hcr", "manual runs have no hcr")}
    for run in result[1:]:
        column, pattern = expected[run.row]
        err = run.error
        assert err is not None and run.meta is None, run.row
        assert err.file == str(runs) and err.row == run.row and err.column == column and err.hint
        assert pd.Series([str(err)]).str.contains(pattern).iloc[0], str(err)


def test_whole_manifest_problems_raise(tmp_path):
    with pytest.raises(PipelineError, match="runs.csv not found"):
        read_manifest(tmp_path / "runs.csv")
    (tmp_path / "runs.csv").write_text("file,participant,day\n")
    with pytest.raises(PipelineError, match="missing column.*hcr, ff, trial, training"):
        read_manifest(tmp_path / "runs.csv")
    (tmp_path / "runs.csv").write_text(RUN_HEADER)
    with pytest.raises(PipelineError, match="participants.csv not found"):
        read_manifest(tmp_path / "runs.csv")


def _snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), os.stat(p).st_mtime_ns) for p in sorted(folder.iterdir())}


def test_hsc_ingest_good_and_bad_runs(short_log, tmp_path, capsys):
    raw = tmp_path / "raw"
    raw.mkdir()
    lab = to_lab(short_log)
    write_csv_log(lab, raw / "p1_manual.csv")
    write_parquet_log(lab, raw / "p1_haptic.parquet")
    write_mat5_log(lab, raw / "p2_manual.mat")
    bad = lab.copy()
    bad.loc[10, "Time_ms"] = bad.loc[9, "Time_ms"]
    write_csv_log(bad, raw / "p2_badtime.csv")
    write_csv_log(lab.drop(columns=["SteeringWheelAngle"]), raw / "p2_nosteer.csv")
    (raw / "p2_empty.csv").write_bytes(b"")
    runs = _manifest(raw, [
        "p1_manual.csv,1,1,,,1,0",
        "p1_haptic.parquet,1,2,R2L1,0.92,1,0",
        "p2_manual.mat,2,1,,,1,0",
        "p2_badtime.csv,2,1,,,2,0",
        "p2_nosteer.csv,2,1,,,3,0",
        "p2_empty.csv,2,1,,,4,0",
        "p3_gone.csv,2,1,,,5,0",
        "p1_manual.csv,7,1,,,1,0",
    ])
    params = tmp_path / "params.yaml"
    ingest = dict(columns={ch: {"column": col, "unit": unit} for ch, (col, unit, _) in LAB.items()}, workers=2)
    params.write_text(yaml.safe_dump({"ingest": ingest, "road": {"directions": SHORT_ROAD_DIRECTIONS}}))
    before = _snapshot(raw)
    out = tmp_path / "runs_out"

    status = main(["--params", str(params), "ingest", str(runs), "--out", str(out), "--no-progress"])

    assert status != 0
    err = capsys.readouterr().err
    assert "5 FAILED" in err
    for name, what in [("p2_badtime.csv", "row 11, column 't'"), ("p2_nosteer.csv", "column 'steer'"),
                       ("p2_empty.csv", "empty file"), ("p3_gone.csv", "not found"), ("runs.csv, row 8", "participant '7'")]:
        line = next(line for line in err.splitlines() if name in line)
        assert what in line, line
    assert err.count("what to do:") == 5
    good = sorted(p.name for p in out.glob("*.parquet"))
    assert good == sorted(["p1_d1_manual_t1.parquet", "p1_d2_R2L1-0.92_t1.parquet", "p2_d1_manual_t1.parquet"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary leftovers
    index = pd.read_csv(out / "index.csv")
    assert sorted(index["file"]) == good
    assert index["n_samples"].tolist() == [len(lab)] * 3
    assert index.set_index("participant")["group"].to_dict() == {1: "R3L5", 2: "curve_cutters"}
    df, meta = read_run(out / "p1_d2_R2L1-0.92_t1.parquet")
    assert meta.condition == {"hcr": "R2L1", "ff": 0.92} and meta.group == "R3L5" and meta.source_file == "p1_haptic.parquet"
    np.testing.assert_allclose(df["steer"], short_log["steer"], rtol=1e-6)
    assert _snapshot(raw) == before  # raw files untouched: same bytes, same mtime


def test_ingest_manifest_all_good_returns_ok(short_log, tmp_path):
    write_parquet_log(to_lab(short_log), tmp_path / "a.parquet")
    runs = _manifest(tmp_path, ["a.parquet,1,1,,,1,1"])
    summary = ingest_manifest(runs, None, tmp_path / "out", lab_config(), RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert summary.ok and summary.ingested == ["p1_d1_manual_train1"]
    assert "1 ingested" in summary.text()


def test_run_order_and_extra_columns_reach_the_metadata(tmp_path):
    (tmp_path / "a.csv").write_text("t\n0\n")
    (tmp_path / "participants.csv").write_text("participant,group,age\n1,R3L5,31\n")
    runs = tmp_path / "runs.csv"
    runs.write_text("file,participant,day,hcr,ff,trial,training,order,group\na.csv,1,2,R2L1,0.5,1,0,7,ignored\n")
    (run,) = read_manifest(runs)
    assert run.error is None
    assert run.meta.extra == {"age": "31", "order": "7"}
    assert run.meta.group == "R3L5"  # participants.csv decides the group


def test_a_manifest_without_runs_is_an_error_saying_what_to_add(tmp_path):
    """A fresh `hsc init` project: the templates have headers only; ingest says what to fill in, not 'no runs' later."""
    from pipeline.ingest.config import Config as IngestConfig
    from pipeline.ingest.canonical import ingest_manifest
    from pipeline.road.config import Config as RoadConfig

    (tmp_path / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n")
    (tmp_path / "participants.csv").write_text("participant,group\n")
    with pytest.raises(PipelineError, match=r"runs.csv: the manifest lists no run -- add one row per logged run"):
        ingest_manifest(tmp_path / "runs.csv", None, tmp_path / "out", IngestConfig(workers=1), RoadConfig(), progress=False)
    assert not (tmp_path / "out").exists()
