"""The road's files are read like the logs and fail once, with the value (issue 23, item 6).

A lab writes ``road.centreline_file`` and ``road.road_file`` as it writes its logs (``;``,
decimal commas, a units row, cp1252, CRLF): they must give the same road as the plain CSV.
A bad vertex is one error naming the file, the row, the column and the text, raised before
any run is read (not once per run by the ingest's workers).
"""

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.ingest.config import Config as IngestConfig
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import check_road_files, default_road, load_centreline, load_road, road_from_config

ROAD = default_road()


def centreline_xy(step_m: float = 2.0) -> np.ndarray:
    """Vertices of the default road's centreline, with full-precision values (so that a
    reader rounding the text differently than Python's float would be seen)."""
    s = np.append(np.arange(0.0, ROAD.length_m, step_m), ROAD.length_m)
    x, y = ROAD.centre_xy(s)
    return np.column_stack([x + 1234.5678901234567, y - 98.76543210987654])


def write_lab_table(path, columns: dict, units: list[str]) -> None:
    """The lab's format: ';'-separated, decimal commas, a units row under the header, cp1252, CRLF."""
    lines = [";".join(columns), ";".join(units)]
    for row in zip(*columns.values()):
        lines.append(";".join(repr(float(v)).replace(".", ",") if isinstance(v, (float, np.floating)) else str(v) for v in row))
    path.write_bytes("\r\n".join(lines).encode("cp1252") + b"\r\n")


def test_lab_centreline_gives_the_plain_csvs_polyline(tmp_path):
    xy = centreline_xy()
    plain = tmp_path / "plain.csv"
    pd.DataFrame({"x": xy[:, 0], "y": xy[:, 1]}).to_csv(plain, index=False, float_format="%.17g")
    lab = tmp_path / "lab.csv"
    write_lab_table(lab, {"x": xy[:, 0], "y": xy[:, 1], "Höhe": xy[:, 0] * 0}, ["m", "m", "m ü. NN"])
    data = lab.read_bytes()
    with pytest.raises(UnicodeDecodeError):  # the file really is cp1252, not UTF-8
        data.decode("utf-8")
    assert b"\r\n" in data and b";" in data and b"," in data

    want = load_centreline(plain)
    np.testing.assert_array_equal(want, xy)  # the plain reader is right ...
    np.testing.assert_array_equal(load_centreline(lab), want)  # ... and the lab's file is the same polyline
    a = road_from_config(RoadConfig(centreline_file=str(plain)))
    b = road_from_config(RoadConfig(centreline_file=str(lab)))
    assert len(a.curves) == 12
    pd.testing.assert_frame_equal(b.curves, a.curves, check_exact=True)


def test_lab_road_file_gives_the_plain_csvs_curves(tmp_path):
    table = dict(start_station=[100.25, 500.5, 910.125], end_station=[250.75, 700.0, 1050.5],
                 direction=["L", "right", "R"], radius=[150.5, 300.0, 204.125])
    plain = tmp_path / "road.csv"
    pd.DataFrame(table).to_csv(plain, index=False)
    lab = tmp_path / "road_lab.txt"
    write_lab_table(lab, table, ["m", "m", "Richtung (L/R)", "m; Krümmung 1/m".replace(";", ",")])
    with pytest.raises(UnicodeDecodeError):
        lab.read_bytes().decode("utf-8")

    a, b = load_road(plain, clothoid_m=30.0), load_road(lab, clothoid_m=30.0)
    assert a.curves["radius_m"].tolist() == [150.5, 300.0, 204.125]
    pd.testing.assert_frame_equal(b.curves, a.curves, check_exact=True)
    assert b.length_m == a.length_m
    c = road_from_config(RoadConfig(road_file=str(lab), clothoid_m=30.0))
    pd.testing.assert_frame_equal(c.curves, a.curves, check_exact=True)


def test_bad_vertex_is_one_error_with_file_row_column_and_text(tmp_path):
    xy = centreline_xy(50.0)
    path = tmp_path / "centreline.csv"
    write_lab_table(path, {"x": xy[:, 0], "y": xy[:, 1]}, ["m", "m"])
    lines = path.read_bytes().split(b"\r\n")
    fields = lines[2 + 6].split(b";")  # data row 7: header and units row above it
    lines[2 + 6] = fields[0] + b";12,3.4"
    path.write_bytes(b"\r\n".join(lines))

    with pytest.raises(PipelineError) as info:
        load_centreline(path)
    err = info.value
    assert (err.file, err.row, err.column) == (str(path), 7, "y")
    assert str(err).startswith(f"{path}, row 7, column 'y': '12,3.4' is not a number")
    assert "line 9 of the file" in err.hint and "';'-separated" in err.hint and "decimal ','" in err.hint
    assert "a units row" in err.hint and "cp1252" not in err.hint  # this file is plain ASCII
    with pytest.raises(PipelineError, match=r"row 7, column 'y': '12,3.4' is not a number"):
        check_road_files(RoadConfig(centreline_file=str(path)))


def test_bad_cells_of_a_plain_file_and_a_road_file_show_their_text(tmp_path):
    path = tmp_path / "centreline.csv"
    path.write_text("x,y\n0,0\n10,0\n20,abc\n30,0\n")
    with pytest.raises(PipelineError, match=r"row 3, column 'y': 'abc' is not a number"):
        load_centreline(path)
    path.write_text("x,y\n0,0\n10,0\n,1\n30,0\n")
    with pytest.raises(PipelineError, match=r"row 3, column 'x': empty cell"):
        load_centreline(path)
    road = tmp_path / "road.csv"
    road.write_text("start_station;end_station;direction;radius\n100;250;L;150.5\n500;700;R;3OO\n")
    with pytest.raises(PipelineError, match=r"row 2, column 'radius': '3OO' is not a number"):
        load_road(road)


def test_a_file_that_changes_is_read_anew_and_an_unchanged_one_once(tmp_path, monkeypatch):
    import os

    from pipeline.road import geometry

    path = tmp_path / "centreline.csv"
    xy = centreline_xy()
    pd.DataFrame({"x": xy[:, 0], "y": xy[:, 1]}).to_csv(path, index=False, float_format="%.17g")
    reads = []
    real = geometry.read_road_table
    monkeypatch.setattr(geometry, "read_road_table", lambda *a, **k: reads.append(a[0]) or real(*a, **k))
    cfg = RoadConfig(centreline_file=str(path))
    first = road_from_config(cfg)
    assert road_from_config(cfg) is first and check_road_files(cfg) is first
    assert len(reads) == 1
    text = path.read_text().splitlines()
    text[5] = "1,2.3.4"
    path.write_text("\n".join(text) + "\n")
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))  # also a same-second, same-size edit is seen
    with pytest.raises(PipelineError, match=r"row 5, column 'y': '2.3.4' is not a number"):
        road_from_config(cfg)
    assert len(reads) == 2


def test_missing_road_file_is_named_by_its_option(tmp_path):
    with pytest.raises(PipelineError, match=r"road.centreline_file not found"):
        check_road_files(RoadConfig(centreline_file=str(tmp_path / "nope.csv")))
    with pytest.raises(PipelineError, match=r"road.road_file not found"):
        check_road_files(RoadConfig(road_file=str(tmp_path / "nope.csv")))
    assert check_road_files(RoadConfig()).length_m == ROAD.length_m  # the default road needs no file


# -- a stage with a bad centreline fails once, before reading any run -----------------------------

def write_study(folder, n_runs: int = 3):
    """A manifest of ``n_runs`` day-1 runs; the logs are never read when the road is bad."""
    folder.mkdir()
    (folder / "participants.csv").write_text("participant,group\n" + "".join(f"{p},R3L5\n" for p in range(1, n_runs + 1)))
    rows = []
    for p in range(1, n_runs + 1):
        (folder / f"p{p}.csv").write_text("t,station,lateral,curvature,steer,torque_driver\n0,0,0,0,0,0\n0.01,0.2,0,0,0,0\n")
        rows.append(f"p{p}.csv,{p},1,,,1,0\n")
    (folder / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n" + "".join(rows))
    return folder / "runs.csv"


def bad_centreline(path):
    xy = centreline_xy(50.0)
    write_lab_table(path, {"x": xy[:, 0], "y": xy[:, 1]}, ["m", "m"])
    lines = path.read_bytes().split(b"\r\n")
    lines[2 + 6] = lines[2 + 6].split(b";")[0] + b";12,3.4"
    path.write_bytes(b"\r\n".join(lines))
    return path


def test_ingest_with_a_bad_centreline_fails_once_before_reading_runs(tmp_path, monkeypatch):
    from pipeline.ingest import canonical as ingest_module

    runs = write_study(tmp_path / "study")
    road_cfg = RoadConfig(centreline_file=str(bad_centreline(tmp_path / "centreline.csv")))
    import pipeline.cache

    # every way a run's log is opened: hashed for the cache key, then ingested and read
    touched = []
    for module, name in [(pipeline.cache, "file_digests"), (ingest_module, "ingest_run"), (ingest_module, "read_log")]:
        real = getattr(module, name)
        monkeypatch.setattr(module, name, lambda *a, _real=real, _name=name, **k: touched.append(_name) or _real(*a, **k))
    with pytest.raises(PipelineError) as info:  # one error for the stage, not a failure per run
        ingest_module.ingest_manifest(runs, None, tmp_path / "out", IngestConfig(workers=1), road_cfg,
                                      progress=False, cache_dir=tmp_path / "cache")
    assert touched == []
    err = info.value
    assert (err.row, err.column) == (7, "y") and "'12,3.4' is not a number" in err.message


def test_hsc_ingest_prints_the_bad_centreline_once(tmp_path, monkeypatch, capsys):
    from pipeline.cli import main

    runs = write_study(tmp_path / "study", n_runs=4)
    bad_centreline(tmp_path / "centreline.csv")
    (tmp_path / "params.yaml").write_text("road:\n  centreline_file: centreline.csv\ningest:\n  workers: 1\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HSC_CACHE_DIR", str(tmp_path / "cache"))
    status = main(["--params", "params.yaml", "ingest", str(runs), "--out", str(tmp_path / "out"), "--no-progress"])
    out = capsys.readouterr()
    text = out.out + out.err
    assert status == 2, text
    assert text.count("'12,3.4' is not a number") == 1, text
    assert "centreline.csv, row 7, column 'y': '12,3.4' is not a number" in text


def test_road_files_and_logs_share_one_detection(tmp_path):
    """The layout a log is read with is the one a road file is read with (one function)."""
    from pipeline.ingest.readers import TextFormat, detect_text_layout, read_log

    log = tmp_path / "log.csv"
    log.write_bytes("Zeit;Lenkmoment;Höhe\r\ns;N·cm;m\r\n0,0;1,5;2\r\n0,01;-2,25;3\r\n".encode("cp1252"))
    layout = detect_text_layout(log, TextFormat())
    assert (layout.delimiter, layout.decimal, layout.units_row, layout.encoding) == (";", ",", True, "cp1252")
    assert layout.names == ("Zeit", "Lenkmoment", "Höhe")  # decoded as cp1252, not replacement characters
    columns, names = read_log(log)
    assert names == ["Zeit", "Lenkmoment", "Höhe"]
    np.testing.assert_array_equal(columns["Lenkmoment"], [1.5, -2.25])
