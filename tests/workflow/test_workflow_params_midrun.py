"""A stage's record holds the params it really used (issue 25, item 2).

``hsc run`` reads params.yaml once and hands the same values to every stage. Here the run
starts with ``metrics.weber_fraction: 0.3`` and params.yaml is put back to 0.1 while it runs
(when the metrics stage has finished): the stages after it still run on 0.3, and none of the
stages that read ``metrics`` is recorded under 0.1, so the next ``hsc run`` recomputes them
(not "nothing to do"), and the tables then hold the 0.1 results of an ordinary run.
A stage run on its own (as ``dvc repro`` runs it) fails if the file changed meanwhile.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pipeline.config import load_params
from pipeline.workflow.record import OWN_LOCK, read_lock
from pipeline.workflow.runner import run_pipeline

from ._tiny import tiny_params

ROOT = Path(__file__).resolve().parents[2]
STAGES = ["ingest", "segment", "classify", "metrics", "objective"]
READ_METRICS = ["classify", "metrics", "objective"]  # the stages of STAGES that read the metrics section
pytestmark = pytest.mark.slow


def _tables(proj: Path) -> dict[str, bytes]:
    files = [*sorted((proj / "reports/tables").glob("objective_*.csv")), proj / "data/processed/condition_metrics.csv"]
    return {p.name: p.read_bytes() for p in files}


def _weber(proj: Path, value: float) -> None:
    path = proj / "params.yaml"
    params = yaml.safe_load(path.read_text())
    params["metrics"]["weber_fraction"] = value
    path.write_text(yaml.safe_dump(params, sort_keys=False))


@pytest.fixture
def project(tmp_path, monkeypatch):
    params = tiny_params(6, 2, ingest={"workers": 2}, metrics={"workers": 2})
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HSC_PROGRESS": "0"}
    env.pop("HSC_CACHE_DIR", None)
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "synth"], cwd=tmp_path, env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (tmp_path / "data/raw/added").mkdir(parents=True, exist_ok=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("HSC_CACHE_DIR", raising=False)
    monkeypatch.setenv("HSC_PROGRESS", "0")
    return tmp_path


def test_params_changed_mid_run_are_never_recorded_and_the_next_run_recomputes(project):
    quiet = lambda *_: None  # noqa: E731
    _weber(project, 0.1)
    run_pipeline(load_params("params.yaml"), "params.yaml", only=STAGES, log=quiet)
    tables_01 = _tables(project)

    _weber(project, 0.3)
    lines: list[str] = []

    def log(line: str) -> None:
        lines.append(line)
        if line.startswith("[metrics] done"):
            _weber(project, 0.1)  # put back while the run goes on

    ran = run_pipeline(load_params("params.yaml"), "params.yaml", only=STAGES, log=log)
    assert ran == READ_METRICS
    assert _tables(project) != tables_01  # the 0.3 results: the run used the values it loaded
    assert any("params.yaml changed while the run went on: not recorded" in line for line in lines)
    entries = read_lock(OWN_LOCK)
    for name in READ_METRICS:  # recorded, if at all, under the values it used (0.3), never under 0.1
        assert name not in entries or entries[name]["params"]["params.yaml"]["metrics"]["weber_fraction"] == 0.3

    lines.clear()
    ran = run_pipeline(load_params("params.yaml"), "params.yaml", only=STAGES, log=lines.append)
    assert ran == READ_METRICS, lines  # not "nothing to do"
    assert _tables(project) == tables_01
    assert run_pipeline(load_params("params.yaml"), "params.yaml", only=STAGES, log=quiet) == []


def test_a_stage_run_alone_fails_when_its_params_change_meanwhile(project, monkeypatch):
    from pipeline import cli
    from pipeline.objective import cli as objective_cli

    run_pipeline(load_params("params.yaml"), "params.yaml", only=STAGES, log=lambda *_: None)
    real = objective_cli._objective if hasattr(objective_cli, "_objective") else None
    handler = cli.build_parser()._subparsers._group_actions[0].choices["objective"].get_default("handler")

    def changing(args, params):
        status = handler(args, params)
        _weber(project, 0.25)  # edited while the stage ran
        return status

    monkeypatch.setattr(cli, "build_parser", _parser_with(cli.build_parser, "objective", changing))
    assert cli.main(["objective"]) == 2
    assert (project / ".hsc/failed/objective.json").exists()  # the failed stage's marker
    from pipeline.report.build import with_failure_banner

    assert "Stage <code>objective</code> failed" in with_failure_banner("<html><body></body></html>", project)
    assert cli.main(["objective"]) == 0  # unchanged now: it succeeds and its marker goes
    assert not (project / ".hsc/failed/objective.json").exists()
    del real


def _parser_with(build, command, handler):
    def build_parser():
        parser = build()
        parser._subparsers._group_actions[0].choices[command].set_defaults(handler=handler)
        return parser
    return build_parser
