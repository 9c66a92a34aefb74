"""A no-op ``hsc run`` from the kept run plan (.hsc/runplan.json), without loading params.yaml.

The plan must give the very keys ``run_pipeline`` computes, print what the full run prints,
and hand over to the full run whenever anything changed: params.yaml, an output, a
completion record, a dependency.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from ._tiny import tiny_params

ROOT = Path(__file__).resolve().parents[2]
STAGES = ["synth", "ingest"]


def _hsc(proj: Path, *args: str, plan: bool = True, importtime: bool = False) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HSC_PROGRESS": "0", "HSC_RUN_PLAN": "1" if plan else "0"}
    env.pop("HSC_CACHE_DIR", None)
    cmd = [sys.executable, *(["-X", "importtime"] if importtime else []), "-m", "pipeline.cli", *args]
    proc = subprocess.run(cmd, cwd=proj, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    proj = tmp_path_factory.mktemp("hsc_fastpath")
    params = tiny_params(2, 1)
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    (proj / "data/raw/added").mkdir(parents=True)
    _hsc(proj, "run", *STAGES)
    assert (proj / ".hsc/runplan.json").exists()
    return proj


def test_plan_keys_are_the_keys_of_run_pipeline(project, monkeypatch):
    from pipeline.config import load_params
    from pipeline.workflow.fastpath import PLAN, _part, key_from_parts
    from pipeline.workflow.stages import _Digests, stage_key, stages_for

    monkeypatch.chdir(project)
    params = load_params("params.yaml")
    plan = json.loads(PLAN.read_text())
    stages = stages_for(params)
    assert [s["name"] for s in plan["stages"]] == [s.name for s in stages]
    digests = _Digests()
    for kept, stage in zip(plan["stages"][1:], stages[1:]):
        deps = {d: digests.path(Path(d)) for d in kept["deps"]}
        assert key_from_parts([_part(kept["cmd"]), kept["sections"], _part(deps)]) == stage_key(stage, params, digests)
    digests.files.save()


def test_noop_run_prints_what_the_full_run_prints_without_pydantic(project):
    fast = _hsc(project, "run", *STAGES, importtime=True)
    full = _hsc(project, "run", *STAGES, plan=False, importtime=True)
    assert "nothing to do" in fast.stdout
    assert fast.stdout == full.stdout
    assert "pydantic" not in fast.stderr and "pandas" not in fast.stderr  # the plan was used
    assert "pydantic" in full.stderr


def test_changed_params_output_or_record_hand_over_to_the_full_run(project, monkeypatch):
    from pipeline.workflow.fastpath import try_noop_run

    monkeypatch.chdir(project)
    lines: list[str] = []
    assert try_noop_run("params.yaml", STAGES, log=lines.append)
    assert lines[-1] == f"hsc run: 0 of {len(STAGES)} stage(s) ran: nothing to do"
    assert not try_noop_run("params.yaml", ["no_such_stage"], log=lines.append)

    index = Path("data/processed/runs/index.csv")  # an output edited since the stage wrote it
    text = index.read_text()
    index.write_text(text + "\n")
    quiet: list[str] = []
    assert not try_noop_run("params.yaml", STAGES, log=quiet.append) and quiet == []
    assert "index.csv changed since the stage wrote it: re-running" in _hsc(project, "run", *STAGES).stdout
    assert try_noop_run("params.yaml", STAGES, log=quiet.append)

    record = Path(".hsc/complete/ingest.json")  # no completion record: the stage is not complete
    saved = record.read_text()
    record.unlink()
    assert not try_noop_run("params.yaml", STAGES, log=quiet.append)
    record.write_text(saved)

    params = Path("params.yaml")  # another params.yaml: the plan's key no longer matches
    original = params.read_text()
    params.write_text(original + "\n# a comment\n")
    assert not try_noop_run("params.yaml", STAGES, log=quiet.append)
    params.write_text(original)
    assert try_noop_run("params.yaml", STAGES, log=quiet.append)

    os.environ["HSC_RUN_PLAN"] = "0"
    try:
        assert not try_noop_run("params.yaml", STAGES, log=quiet.append)
    finally:
        del os.environ["HSC_RUN_PLAN"]
