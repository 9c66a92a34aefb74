"""Re-ingesting skips runs whose raw bytes, metadata and parameters are unchanged."""

import pandas as pd

from pipeline.ingest import ingest_manifest
from pipeline.road.config import Config as RoadConfig
from pipeline.schema import read_run_meta

from .conftest import SHORT_ROAD_DIRECTIONS, lab_config, to_lab, write_csv_log

RUN_HEADER = "file,participant,day,hcr,ff,trial,training\n"


def _setup(tmp_path, short_log):
    lab = to_lab(short_log)
    write_csv_log(lab, tmp_path / "a.csv")
    write_csv_log(lab, tmp_path / "b.csv")
    (tmp_path / "participants.csv").write_text("participant,group\n1,R3L5\n")
    runs = tmp_path / "runs.csv"
    runs.write_text(RUN_HEADER + "a.csv,1,1,,,1,0\nb.csv,1,1,,,2,0\n")
    return lab, runs


def test_unchanged_runs_are_not_redone(tmp_path, short_log):
    lab, runs = _setup(tmp_path, short_log)
    out = tmp_path / "out"
    cfg = lab_config()
    first = ingest_manifest(runs, None, out, cfg, RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert first.ok and sorted(first.ingested) == ["p1_d1_manual_t1", "p1_d1_manual_t2"] and first.cached == []
    mtimes = {p.name: p.stat().st_mtime_ns for p in out.glob("*.parquet")}

    second = ingest_manifest(runs, None, out, cfg, RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert sorted(second.cached) == sorted(first.ingested)
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.parquet")} == mtimes
    assert len(pd.read_csv(second.index)) == 2

    changed = lab.copy()
    changed.iloc[5, changed.columns.get_loc("SteeringWheelAngle")] += 0.001  # one raw value differs
    write_csv_log(changed, tmp_path / "b.csv")
    third = ingest_manifest(runs, None, out, cfg, RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert third.cached == ["p1_d1_manual_t1"]
    assert (out / "p1_d1_manual_t2.parquet").stat().st_mtime_ns != mtimes["p1_d1_manual_t2.parquet"]

    # a parameter change redoes every run
    fourth = ingest_manifest(runs, None, out, lab_config(max_gap_s=0.3), RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert fourth.cached == []
    # the key of a run is stored in its file
    assert len(read_run_meta(out / "p1_d1_manual_t1.parquet").extra["ingest_key"]) == 32


def test_run_in_two_manifests_is_an_error_for_both(tmp_path, short_log):
    _, runs = _setup(tmp_path, short_log)
    extra = tmp_path / "added" / "1"
    extra.mkdir(parents=True)
    write_csv_log(to_lab(short_log), extra / "a.csv")
    (extra / "participants.csv").write_text("participant,group\n1,R3L5\n")
    (extra / "runs.csv").write_text(RUN_HEADER + "a.csv,1,1,,,1,0\n")
    summary = ingest_manifest([runs, extra / "runs.csv"], None, tmp_path / "out", lab_config(), RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert summary.ingested == ["p1_d1_manual_t2"]
    assert len(summary.failures) == 2
    assert all("listed in two manifests" in f.what for f in summary.failures)


def test_raw_digests_rehash_only_files_whose_size_or_mtime_changed(tmp_path):
    # ingest records its raw files' digests with pipeline.cache.file_digests
    import os

    from pipeline.cache import file_digest, file_digests

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("t\n0\n")
    b.write_text("t\n1\n")
    record = tmp_path / "digests.json"
    assert file_digests([a, b], record) == [file_digest(a), file_digest(b)]
    st = b.stat()
    b.write_text("t\n2\n")  # same size; put the old mtime back: taken as unchanged (raw data are immutable)
    os.utime(b, ns=(st.st_atime_ns, st.st_mtime_ns))
    old_b = file_digests([a, b], record)[1]
    assert old_b != file_digest(b)
    os.utime(b, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))  # a new modification time: re-hashed
    assert file_digests([a, b], record)[1] == file_digest(b)


def test_digest_record_serves_calls_over_different_files(tmp_path):
    import json

    from pipeline.cache import file_digests

    a, b = tmp_path / "a.bin", tmp_path / "b.bin"
    a.write_bytes(b"1")
    b.write_bytes(b"2")
    record = tmp_path / "d.json"
    file_digests([a], record)
    file_digests([b], record)
    assert set(json.loads(record.read_text())) == {str(a.resolve()), str(b.resolve())}
