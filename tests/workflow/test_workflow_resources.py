"""Resource errors (disk full, read-only folder, missing permission) are one line, exit 2, nothing half-written.

The tests run as root, for whom chmod does not make a folder read-only; the failures are
simulated where the operating system would report them (``os.replace``, ``os.open``,
``os.mkdir``), only for paths inside the test's output folder.
"""

import errno
import importlib.util
import os
import pickle
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.errors import PipelineError, ResourceError, resource_error
from pipeline.io import atomic_path, write_csv

ROOT = Path(__file__).resolve().parents[2]


def _fail_inside(monkeypatch, module, name, folder: Path, code: int, match=lambda args: True):
    """Make ``module.name`` raise OSError(code) when its path argument lies in ``folder``."""
    original = getattr(module, name)

    def failing(*args, **kwargs):
        paths = [str(a) for a in (*args, *kwargs.values()) if isinstance(a, (str, os.PathLike))]
        if any(p.startswith(str(folder)) for p in paths) and match(paths):
            raise OSError(code, os.strerror(code), paths[-1])
        return original(*args, **kwargs)

    monkeypatch.setattr(module, name, failing)


def test_resource_error_text_names_path_and_remedy():
    err = resource_error(OSError(errno.ENOSPC, "No space left on device"), "out/a.csv")
    assert isinstance(err, ResourceError) and isinstance(err, PipelineError)
    assert str(err) == "out/a.csv: cannot write: no space left on device -- free disk space (or write elsewhere) and run the stage again"
    assert resource_error(OSError(errno.EIO, "I/O error"), "x") is None  # not a resource problem: left as it is
    back = pickle.loads(pickle.dumps(err))  # crosses from a worker process intact
    assert type(back) is ResourceError and str(back) == str(err) and back.errno_code == errno.ENOSPC


@pytest.mark.parametrize("code, what", [(errno.ENOSPC, "no space left on device"), (errno.EROFS, "read-only file system"),
                                        (errno.EACCES, "permission denied")])
def test_atomic_write_failure_leaves_nothing(tmp_path, monkeypatch, code, what):
    import pandas as pd

    target = tmp_path / "out" / "table.csv"
    target.parent.mkdir()
    _fail_inside(monkeypatch, os, "replace", tmp_path / "out", code)
    with pytest.raises(ResourceError, match=what) as info:
        write_csv(pd.DataFrame({"a": [1, 2]}), target)
    assert info.value.file == str(target)
    assert list(target.parent.iterdir()) == []  # neither the table nor its temporary file


def test_unwritable_folder_is_a_resource_error(tmp_path, monkeypatch):
    _fail_inside(monkeypatch, os, "open", tmp_path / "ro", errno.EROFS)  # where the temporary file is created
    (tmp_path / "ro").mkdir()
    with pytest.raises(ResourceError, match="read-only file system"):
        with atomic_path(tmp_path / "ro" / "a.txt") as tmp:
            tmp.write_text("never")


# -- through `hsc`, with the failures in the pool's workers -------------------------------------------
N_RUNS = 12


@pytest.fixture
def ingest_project(tmp_path):
    spec = importlib.util.spec_from_file_location("hsc_test_drive_resources", ROOT / "tests" / "ingest" / "drive_helper.py")
    helper = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(helper)
    raw = tmp_path / "raw"
    raw.mkdir()
    helper.drive_log(duration_s=27.0).to_parquet(raw / "drive.parquet", index=False)
    for t in range(1, N_RUNS + 1):  # one log per run (a log listed twice is refused)
        os.link(raw / "drive.parquet", raw / f"drive_{t}.parquet")
    (raw / "participants.csv").write_text("participant,group\n1,R3L5\n")
    (raw / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n"
                                  + "".join(f"drive_{t}.parquet,1,1,,,{t},0\n" for t in range(1, N_RUNS + 1)))
    # the short log drives the first curve: a one-curve road (ingest refuses a log that misses a curve)
    (tmp_path / "params.yaml").write_text("road:\n  directions: L\ningest:\n  workers: 2\n")
    return tmp_path


def _hsc_ingest(proj: Path, capsys) -> tuple[int, list[str]]:
    status = main(["--params", str(proj / "params.yaml"), "ingest", str(proj / "raw/runs.csv"), "--out", str(proj / "out"), "--no-progress"])
    return status, capsys.readouterr().err.strip().splitlines()


def test_disk_full_in_the_workers_is_one_line(ingest_project, monkeypatch, capsys):
    """Every run's write fails in a worker: one message for the stage, not one per run."""
    out = ingest_project / "out"
    _fail_inside(monkeypatch, os, "replace", out, errno.ENOSPC, match=lambda paths: paths[-1].endswith(".parquet"))
    status, lines = _hsc_ingest(ingest_project, capsys)
    assert status == 2
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"hsc ingest: error: {out}/p1_d1_manual_t")
    assert "cannot write: no space left on device -- free disk space" in lines[0]
    assert sorted(p.name for p in out.iterdir() if p.suffix in (".parquet", ".tmp") or p.name.startswith(".")) == []
    assert not (out / "index.csv").exists()


def test_read_only_output_folder_is_one_line(ingest_project, monkeypatch, capsys):
    out = ingest_project / "out"
    _fail_inside(monkeypatch, os, "mkdir", out, errno.EROFS)
    status, lines = _hsc_ingest(ingest_project, capsys)
    assert status == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"hsc ingest: error: {out}/") and "read-only file system" in lines[0]
    assert not out.exists()


def test_os_error_outside_the_atomic_writes_is_one_line(monkeypatch, capsys, tmp_path):
    import pipeline.ingest.cli as ingest_cli

    def handle(args, params):
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp_path / "secret.csv"))

    monkeypatch.setattr(ingest_cli, "handle", handle)
    (tmp_path / "params.yaml").write_text("report: {}\n")
    status = main(["--params", str(tmp_path / "params.yaml"), "ingest"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert lines == [f"hsc ingest: error: {tmp_path / 'secret.csv'}: cannot access: permission denied -- "
                     "give yourself access to it and its folder (or write elsewhere) and run the stage again"]
