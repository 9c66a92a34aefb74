"""A stage is complete only when it says so (issue 14, item 1).

``hsc run`` writes the stage's entry in its record (``.hsc/lock.yaml`` here, no DVC project: the
command, params and every dependency's and output's MD5, as in dvc.lock) after the stage
succeeded, and drops it before the stage starts. Killed runs
(SIGKILL and SIGINT, by the pid of ``hsc run``) during ingest and during metrics, and damaged
intermediate outputs (a truncated run, a truncated condition_metrics.csv), must end, after the
next ``hsc run``, in tables identical to those of one uninterrupted run of the same raw data.

One tiny synthetic experiment (6 day-1 drivers, 2 + 2 day-2 drivers, a two-curve road) is
synthesised once; the uninterrupted baseline runs once per module.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from ._tiny import tiny_params

psutil = pytest.importorskip("psutil")

ROOT = Path(__file__).resolve().parents[2]
STAGES = ["ingest", "metrics"]  # metrics reads the runs only: the two per-run stages of the issue


def _env() -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HSC_PROGRESS": "0", "PYTHONUNBUFFERED": "1"}
    env.pop("HSC_CACHE_DIR", None)  # the project's own data/cache, as a user has it
    return env


def _hsc(proj: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *args], cwd=proj, env=_env(),
                          capture_output=True, text=True, timeout=timeout)


def _tables(proj: Path) -> dict[str, bytes]:
    """Every file of data/processed (the runs, their index, the metrics tables), by content."""
    root = proj / "data/processed"
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and not any(part.startswith(".") for part in p.relative_to(root).parts)}


def _entries(proj: Path) -> dict:
    from pipeline.workflow.record import OWN_LOCK, read_lock

    return read_lock(proj / OWN_LOCK)


@pytest.fixture(scope="module")
def raw_experiment(tmp_path_factory):
    """The raw logs and manifests of a tiny synthetic experiment, and its params.yaml."""
    proj = tmp_path_factory.mktemp("hsc_complete_raw")
    params = tiny_params(6, 2, ingest={"workers": 2}, metrics={"workers": 2})
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    proc = _hsc(proj, "synth")
    assert proc.returncode == 0, proc.stderr[-3000:]
    (proj / "data/raw/added").mkdir(parents=True, exist_ok=True)
    return proj


def _project(raw_experiment: Path, tmp_path: Path, with_cache_of: Path | None = None) -> Path:
    """A fresh project holding the raw experiment (and, if given, a copy of another project's
    ingest cache: its runs are then linked, not recomputed)."""
    proj = tmp_path / "proj"
    shutil.copytree(raw_experiment / "data/raw", proj / "data/raw", copy_function=os.link)
    shutil.copy(raw_experiment / "params.yaml", proj / "params.yaml")
    if with_cache_of is not None:  # real copies (a truncation must not reach the other project)
        shutil.copytree(with_cache_of / "data/cache/ingest", proj / "data/cache/ingest")
    return proj


@pytest.fixture(scope="module")
def baseline(raw_experiment, tmp_path_factory):
    """One uninterrupted `hsc run ingest metrics`: its project and its tables."""
    proj = _project(raw_experiment, tmp_path_factory.mktemp("hsc_complete_baseline"))
    proc = _hsc(proj, "run", *STAGES)
    assert proc.returncode == 0, proc.stderr[-3000:]
    tables = _tables(proj)
    assert "condition_metrics.csv" in tables and sum(name.startswith("runs/") for name in tables) > 20
    return proj, tables


def _wait_for(condition, timeout_s: float = 60.0, what: str = "condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture
def started():
    """Processes a test started, killed by pid at the end whatever the outcome."""
    procs: list = []
    yield procs
    for proc in procs:
        try:
            proc.kill()
        except (psutil.NoSuchProcess, ProcessLookupError, OSError):
            pass


def _interrupt(proj: Path, started: list, stage: str, signame: str) -> None:
    """Start `hsc run ingest metrics` and send ``signame`` to its pid while ``stage`` runs."""
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli", "run", *STAGES], cwd=proj, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    parent = psutil.Process(proc.pid)
    started.append(parent)
    if stage == "ingest":  # the first runs are in the output folder, the stage is far from done
        _wait_for(lambda: len(list((proj / "data/processed/runs").glob("*.parquet"))) >= 2, what="ingested runs")
    else:  # ingest has its record, metrics' worker pool is working
        _wait_for(lambda: "ingest" in _entries(proj), what="ingest complete")
        _wait_for(lambda: len(parent.children()) >= 2, what="metrics workers")
    started += parent.children(recursive=True)
    proc.send_signal(getattr(signal, signame))
    proc.communicate(timeout=30)
    assert proc.returncode == (-9 if signame == "SIGKILL" else 130)
    # the kill came in the middle of the stage: it is not recorded
    assert stage not in _entries(proj)


@pytest.mark.parametrize("stage", ["ingest", "metrics"])
@pytest.mark.parametrize("signame", ["SIGKILL", "SIGINT"])
def test_a_killed_run_is_finished_by_the_next_one_with_identical_tables(raw_experiment, baseline, tmp_path, started,
                                                                          stage, signame):
    base_proj, base_tables = baseline
    # the metrics case starts with an ingest cache, as a user re-running after adding data has one
    proj = _project(raw_experiment, tmp_path, with_cache_of=base_proj if stage == "metrics" else None)
    _interrupt(proj, started, stage, signame)
    proc = _hsc(proj, "run", *STAGES)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"[{stage}] up to date" not in proc.stdout
    assert _tables(proj) == base_tables
    # and now everything is complete
    again = _hsc(proj, "run", *STAGES)
    assert "[ingest] up to date" in again.stdout and "[metrics] up to date" in again.stdout


def test_a_truncated_run_file_is_named_and_made_anew(raw_experiment, baseline, tmp_path):
    base_proj, base_tables = baseline
    proj = _project(raw_experiment, tmp_path, with_cache_of=base_proj)
    assert _hsc(proj, "run", *STAGES).returncode == 0
    run = sorted((proj / "data/processed/runs").glob("*.parquet"))[3]
    # through the hard link, the cache entry is truncated too: it must not be trusted either
    with open(run, "r+b") as fh:
        fh.truncate(run.stat().st_size // 2)
    # a stage run on its own says what is wrong in one line, no ArrowInvalid traceback
    direct = _hsc(proj, "metrics", "--runs", "data/processed/runs", "--out", "data/processed/curve_metrics.parquet")
    assert direct.returncode != 0
    assert run.name in direct.stderr and "Traceback" not in direct.stderr and "ArrowInvalid" not in direct.stderr
    proc = _hsc(proj, "run", *STAGES)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rel = run.relative_to(proj).as_posix()
    assert f"[ingest] {rel} changed since the stage wrote it: re-running" in proc.stdout
    assert ": 1 ingested, " in proc.stdout  # that run only: the others' cache entries are intact
    assert _tables(proj) == base_tables


def test_a_truncated_condition_table_is_named_and_recomputed(raw_experiment, baseline, tmp_path):
    base_proj, base_tables = baseline
    proj = _project(raw_experiment, tmp_path, with_cache_of=base_proj)
    assert _hsc(proj, "run", *STAGES).returncode == 0
    table = proj / "data/processed/condition_metrics.csv"
    table.write_bytes(table.read_bytes()[: table.stat().st_size // 3])
    proc = _hsc(proj, "run", *STAGES)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "[ingest] up to date" in proc.stdout
    assert "[metrics] data/processed/condition_metrics.csv changed since the stage wrote it: re-running" in proc.stdout
    assert _tables(proj) == base_tables
    from pipeline.cache import file_md5

    outs = {o["path"]: o["md5"] for o in _entries(proj)["metrics"]["outs"]}
    assert outs["data/processed/condition_metrics.csv"] == file_md5(table)
