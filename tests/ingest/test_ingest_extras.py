"""Optional dependencies: without h5py (the `mat` extra) only MATLAB v7.3 logs need it, and a
command that meets one stops with one line naming the extra to install."""

import sys

import h5py
import pytest
import yaml

from pipeline.cli import main
from pipeline.errors import MissingExtra, PipelineError, need_extra, take_resource_error
from pipeline.ingest.readers import _is_hdf5, read_log

from .conftest import LAB, SHORT_ROAD_DIRECTIONS, to_lab, write_csv_log, write_mat5_log, write_mat73_log

MAT_LINE = 'reading MATLAB v7.3 logs needs h5py: pip install "hsc-pipeline[mat]"'


def test_hdf5_found_by_its_signature_as_h5py_finds_it(short_log, tmp_path):
    lab = to_lab(short_log.iloc[:50])
    files = [write_mat73_log(lab, tmp_path / "v73.mat"), write_mat5_log(lab, tmp_path / "v5.mat"),
             write_csv_log(lab, tmp_path / "log.csv")]
    with h5py.File(tmp_path / "plain.h5", "w") as fh:  # no user block: the signature at byte 0
        fh["x"] = [1.0, 2.0]
    files.append(tmp_path / "plain.h5")
    (tmp_path / "short.mat").write_bytes(b"\x89HDF")  # shorter than a signature
    files.append(tmp_path / "short.mat")
    assert [_is_hdf5(p) for p in files] == [h5py.is_hdf5(p) for p in files] == [True, False, False, True, False]


def test_without_h5py_a_v73_log_names_the_extra_and_v5_still_reads(short_log, tmp_path, monkeypatch):
    lab = to_lab(short_log.iloc[:50])
    v73 = write_mat73_log(lab, tmp_path / "v73.mat")
    v5 = write_mat5_log(lab, tmp_path / "v5.mat")
    monkeypatch.setitem(sys.modules, "h5py", None)  # `import h5py` raises ImportError
    columns, _ = read_log(v5, ["Time_ms"])
    assert len(columns["Time_ms"]) == 50
    with pytest.raises(MissingExtra) as caught:
        read_log(v73, ["Time_ms"])
    assert str(caught.value) == MAT_LINE
    assert isinstance(caught.value, PipelineError) and caught.value.extra == "mat"
    # noted, so that a per-run function reporting its run's errors still stops the stage
    assert take_resource_error() is caught.value


def test_need_extra_returns_the_module():
    assert need_extra("h5py", "mat", "reading MATLAB v7.3 logs") is h5py


@pytest.mark.parametrize("workers", [1, 2])
def test_hsc_ingest_without_h5py_stops_with_one_line(short_log, tmp_path, monkeypatch, capsys, workers):
    raw = tmp_path / "raw"
    raw.mkdir()
    lab = to_lab(short_log)
    write_mat73_log(lab, raw / "p1_manual.mat")
    write_csv_log(lab, raw / "p2_manual.csv")
    (raw / "participants.csv").write_text("participant,group,manual_class\n1,R3L5,R3L5\n2,curve_cutters,R2L1\n")
    runs = raw / "runs.csv"
    runs.write_text("file,participant,day,hcr,ff,trial,training\np1_manual.mat,1,1,,,1,0\np2_manual.csv,2,1,,,1,0\n")
    params = tmp_path / "params.yaml"
    ingest = dict(columns={ch: {"column": col, "unit": unit} for ch, (col, unit, _) in LAB.items()}, workers=workers)
    params.write_text(yaml.safe_dump({"ingest": ingest, "road": {"directions": SHORT_ROAD_DIRECTIONS}}))
    monkeypatch.setitem(sys.modules, "h5py", None)

    status = main(["--params", str(params), "ingest", str(runs), "--out", str(tmp_path / "out"), "--no-progress"])

    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"hsc ingest: error: {MAT_LINE}"]


def test_scheduler_without_dask_names_the_extra(monkeypatch):
    from pipeline.parallel import map_runs

    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(MissingExtra, match=r'^--scheduler \(a Dask cluster\) needs dask.distributed: pip install "hsc-pipeline\[dask\]"$'):
        map_runs(abs, [1, 2], scheduler="tcp://127.0.0.1:1", progress=False)
    take_resource_error()
