"""Stopping: Ctrl-C / SIGTERM stop the whole local pool, and no worker outlives its parent.

Every test checks by process id (psutil) that the workers it saw are gone afterwards, and that
no temporary file of an unfinished write (``.<name>.<random>.tmp``) is left.
"""

import importlib.util
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

psutil = pytest.importorskip("psutil")

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "HSC_PROGRESS": "0"}

# A parent that maps a slow function over 8 items on 2 workers; each worker opens an atomic
# write and stays inside it (a temporary file exists) until it is stopped.
POOL_SCRIPT = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from pipeline import parallel
    from pipeline.errors import install_stop_handlers
    from pipeline.io import atomic_path

    OUT = Path(sys.argv[1])

    def slow_write(i):
        with atomic_path(OUT / f"{i}.txt") as tmp:
            tmp.write_text("half")
            time.sleep(60)
        return i

    if __name__ == "__main__":
        if "--no-prctl" in sys.argv:
            parallel._parent_death_signal = lambda signum: False  # only the getppid watcher is left
        install_stop_handlers()
        try:
            parallel.map_runs(slow_write, range(8), workers=2)
        except KeyboardInterrupt as err:
            sys.exit(getattr(err, "exit_status", 130))
""")


@pytest.fixture
def reap():
    """Processes a test started, killed by pid at the end whatever the outcome (a failing test
    must not leave 60-second sleepers behind)."""
    started: list = []
    yield started
    for proc in started:
        try:
            proc.kill()
        except (psutil.NoSuchProcess, ProcessLookupError, OSError):
            pass


def _gone(proc, timeout_s: float) -> bool:
    """Whether ``proc`` has exited (an unreaped zombie counts as exited) within ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if proc.status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def _wait_for(condition, timeout_s: float = 30.0, what: str = "condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob(".*.tmp")) if folder.exists() else []


def _start_pool(tmp_path, reap, *extra):
    script = tmp_path / "pool_script.py"
    script.write_text(POOL_SCRIPT)
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.Popen([sys.executable, str(script), str(out), *extra], env=ENV, cwd=tmp_path)
    parent = psutil.Process(proc.pid)
    # both workers are inside their write: two temporary files exist
    _wait_for(lambda: len(_temporaries(out)) == 2, what="two workers writing")
    workers = parent.children()
    reap += [parent, *workers]
    assert len(workers) == 2
    return proc, workers, out


@pytest.mark.parametrize("mechanism", ["prctl", "getppid"])
def test_no_worker_survives_its_parents_sigkill(tmp_path, reap, mechanism):
    proc, workers, out = _start_pool(tmp_path, reap, *(["--no-prctl"] if mechanism == "getppid" else []))
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    for worker in workers:
        assert _gone(worker, 5.0), f"worker {worker.pid} still alive after its parent's SIGKILL"
    assert _temporaries(out) == []  # each worker removed its unfinished file before exiting
    assert sorted(p.name for p in out.iterdir()) == []


@pytest.mark.parametrize("signame, status", [("SIGINT", 130), ("SIGTERM", 143)])
def test_stop_signal_stops_the_pool_at_once(tmp_path, reap, signame, status):
    proc, workers, out = _start_pool(tmp_path, reap)
    t0 = time.monotonic()
    proc.send_signal(getattr(signal, signame))
    assert proc.wait(10) == status
    assert time.monotonic() - t0 < 5.0  # not the 60 s of the queued work
    for worker in workers:
        assert _gone(worker, 1.0), f"worker {worker.pid} still alive"
    assert _temporaries(out) == [] and sorted(p.name for p in out.iterdir()) == []


def _fail_first(i):
    if i == 0:
        raise ValueError("run 0 is broken")
    time.sleep(60)
    return i


def test_an_error_in_one_run_stops_the_other_runs(tmp_path):
    from pipeline.parallel import map_runs

    me = psutil.Process()
    before = {p.pid for p in me.children()}
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="run 0 is broken"):
        map_runs(_fail_first, range(6), workers=2)
    assert time.monotonic() - t0 < 10.0  # the pool did not work through the queue (5 x 60 s)
    assert [p.pid for p in me.children() if p.pid not in before and not _gone(p, 2.0)] == []


# -- `hsc` itself, during a parallel stage (ingest of a small synthetic dataset) ---------------------
N_RUNS = 150  # ~0.05 s each on 2 cores: the stage is far from done when the signal comes


def _drive_log():
    spec = importlib.util.spec_from_file_location("hsc_test_drive_interrupt", ROOT / "tests" / "ingest" / "drive_helper.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.drive_log()


@pytest.fixture(scope="module")
def ingest_project(tmp_path_factory):
    """A project whose main manifest lists one full-road log N_RUNS times (distinct trials)."""
    proj = tmp_path_factory.mktemp("hsc_interrupt")
    raw = proj / "data/raw/synthetic"
    raw.mkdir(parents=True)
    (proj / "data/raw/added").mkdir()
    _drive_log().to_parquet(raw / "drive.parquet", index=False)
    for t in range(1, N_RUNS + 1):  # one log per run (a log listed twice is refused); hard links cost no space
        os.link(raw / "drive.parquet", raw / f"drive_{t}.parquet")
    (raw / "participants.csv").write_text("participant,group\n1,R3L5\n")
    (raw / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n"
                                  + "".join(f"drive_{t}.parquet,1,1,,,{t},0\n" for t in range(1, N_RUNS + 1)))
    (proj / "params.yaml").write_text("experiment:\n  manifest: data/raw/synthetic/runs.csv\n  questionnaires: null\n"
                                      "ingest:\n  workers: 2\n")
    return proj


@pytest.mark.parametrize("command", [["ingest", "data/raw/synthetic/runs.csv", "--out", "data/processed/runs", "--no-progress"],
                                     ["run", "ingest"]], ids=["hsc-ingest", "hsc-run"])
@pytest.mark.parametrize("signame, status", [("SIGINT", 130), ("SIGTERM", 143)])
def test_hsc_stopped_during_ingest(ingest_project, reap, command, signame, status):
    import shutil

    out = ingest_project / "data/processed/runs"
    shutil.rmtree(ingest_project / "data/processed", ignore_errors=True)
    shutil.rmtree(ingest_project / ".hsc", ignore_errors=True)
    shutil.rmtree(ingest_project / "data/cache", ignore_errors=True)  # else the runs are linked from the cache, with no pool
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli", *command], cwd=ingest_project, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    parent = psutil.Process(proc.pid)
    reap.append(parent)
    _wait_for(lambda: out.is_dir() and any(out.glob("*.parquet")), what="the first ingested run")
    workers = parent.children()
    reap += workers
    assert len(workers) == 2
    t0 = time.monotonic()
    proc.send_signal(getattr(signal, signame))
    _, err = proc.communicate(timeout=20)
    elapsed = time.monotonic() - t0
    assert proc.returncode == status, err
    assert elapsed < 5.0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"hsc {command[0]}: stopped by {signame}")
    if command[0] == "run":
        assert f"stopped by {signame} during ingest" in lines[0]
    for worker in workers:
        assert _gone(worker, 1.0), f"worker {worker.pid} still alive"
    assert _temporaries(out) == []
    assert len(list(out.glob("*.parquet"))) < N_RUNS  # it stopped early
    assert not (out / "index.csv").exists()  # the stage did not pretend to finish


def _fail_zero(i):
    if i == 0:
        raise ValueError("run 0 is broken")
    return i


def test_dask_workers_are_not_the_pools_and_stay_up():
    """A failing map on a Dask cluster stops this command's tasks, not the cluster's workers."""
    distributed = pytest.importorskip("dask.distributed")
    from pipeline.parallel import map_runs

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            pids = set(client.run(os.getpid).values())
        with pytest.raises(ValueError, match="run 0 is broken"):
            map_runs(_fail_zero, range(6), scheduler=cluster.scheduler_address)
        with distributed.Client(cluster) as client:
            assert set(client.run(os.getpid).values()) == pids  # the same worker processes, still up
        assert map_runs(_fail_zero, range(1, 4), scheduler=cluster.scheduler_address) == [1, 2, 3]


def test_a_temporary_file_is_registered_before_it_exists(tmp_path, monkeypatch):
    """A stop signal can run its handler between any two statements: the temporary file must be
    known to remove_unfinished_files from the moment it is created until after it is gone."""
    from pipeline import io

    seen = []
    real_open = os.open

    def checked_open(path, flags, *args):
        seen.append(Path(path) in io._LIVE_TEMPS and not Path(path).exists())
        return real_open(path, flags, *args)

    monkeypatch.setattr(io.os, "open", checked_open)
    target = tmp_path / "out.csv"
    with io.atomic_path(target) as tmp:
        tmp.write_text("a\n")
        assert tmp in io._LIVE_TEMPS and tmp.name.startswith(".out.csv.") and tmp.suffix == ".tmp"
    assert seen == [True] and target.read_text() == "a\n" and not io._LIVE_TEMPS
    with pytest.raises(RuntimeError), io.atomic_path(target) as tmp:  # a failed block: removed, then forgotten
        tmp.write_text("half")
        raise RuntimeError
    assert target.read_text() == "a\n" and not list(tmp_path.glob(".*.tmp")) and not io._LIVE_TEMPS
    # stopped while writing: the handler's cleanup finds the file
    with pytest.raises(FileNotFoundError), io.atomic_path(tmp_path / "b.csv") as tmp:
        tmp.write_text("partial")
        assert io.remove_unfinished_files() == [tmp] and not tmp.exists()  # then the worker exits
    assert not (tmp_path / "b.csv").exists() and not io._LIVE_TEMPS
