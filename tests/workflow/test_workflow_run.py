"""hsc run: skips what is up to date, and a failing stage leaves earlier outputs intact."""

from pathlib import Path

import pytest

import pipeline.workflow.stages as stages
from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.workflow.runner import run_pipeline
from pipeline.workflow.stages import Stage

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def toy_graph(tmp_path, monkeypatch):
    """Two real commands: a schedule (stage 1) and the questionnaire analysis (stage 2)."""
    monkeypatch.chdir(tmp_path)
    q = tmp_path / "q.csv"
    q.write_text((ROOT / "data/raw/questionnaires.csv").read_text())
    graph = [
        Stage("plan", "hsc schedule --participants 4 --group R3L5 --out plan.csv", deps=(), params=(), outs=("plan.csv",)),
        Stage("subjective", "hsc subjective --data q.csv --out-dir out", deps=("q.csv", "plan.csv"),
              params=("subjective",), outs=("out/tables/subjective_kruskal.csv",)),
    ]
    monkeypatch.setattr(stages, "stages_for", lambda params: graph)
    return tmp_path, q


def test_second_run_skips_and_a_change_reruns_only_downstream(toy_graph):
    root, q = toy_graph
    params = parse_params({})
    assert run_pipeline(params, "params.yaml", log=lambda *_: None) == ["plan", "subjective"]
    assert run_pipeline(params, "params.yaml", log=lambda *_: None) == []
    q.write_text(q.read_text() + "\n")  # same rows, different bytes: the dependant stage re-runs
    assert run_pipeline(params, "params.yaml", log=lambda *_: None) == ["subjective"]


def test_failing_stage_keeps_earlier_outputs_and_its_previous_output(toy_graph):
    root, q = toy_graph
    params = parse_params({})
    run_pipeline(params, "params.yaml", log=lambda *_: None)
    table = root / "out/tables/subjective_kruskal.csv"
    before = table.read_bytes()
    plan_before = (root / "plan.csv").read_bytes()
    text = q.read_text().splitlines()
    text[1] = text[1].replace(",8,A,", ",11,A,", 1)  # a CARS rating out of range
    q.write_text("\n".join(text) + "\n")
    with pytest.raises(PipelineError, match="stage 'subjective' failed"):
        run_pipeline(params, "params.yaml", log=lambda *_: None)
    assert (root / "plan.csv").read_bytes() == plan_before
    assert table.read_bytes() == before  # the failed stage wrote nothing
    # and it is not marked done: the next run tries it again
    with pytest.raises(PipelineError):
        run_pipeline(params, "params.yaml", log=lambda *_: None)


def test_the_record_holds_what_dvc_lock_would_hold(toy_graph):
    """Without DVC the record is .hsc/lock.yaml, in dvc.lock's format: the command, the params
    sections and the MD5 of every dependency and output (a folder: DVC's ``.dir`` hash)."""
    import hashlib
    import json

    import yaml

    root, q = toy_graph
    params = parse_params({})
    lines: list[str] = []
    run_pipeline(params, "params.yaml", log=lines.append)
    lock = yaml.safe_load((root / ".hsc/lock.yaml").read_text())
    assert lock["schema"] == "2.0"
    plan = lock["stages"]["plan"]
    md5 = hashlib.md5((root / "plan.csv").read_bytes()).hexdigest()
    assert plan == {"cmd": graph_cmd(), "outs": [{"path": "plan.csv", "hash": "md5", "md5": md5,
                                                  "size": (root / "plan.csv").stat().st_size}]}
    subjective = lock["stages"]["subjective"]
    assert subjective["deps"][1]["md5"] == md5
    assert subjective["params"]["params.yaml"]["subjective"] == params.subjective.model_dump(mode="json")
    # a folder: the MD5 of DVC's JSON list of its files, ".dir" appended
    stages.stages_for(params).append(Stage("folder", "hsc schedule --participants 2 --group R3L5 --out p.csv",
                                           deps=("out/tables",), params=(), outs=("p.csv",)))
    run_pipeline(params, "params.yaml", log=lambda *_: None)
    folder = root / "out/tables"
    listing = [{"md5": hashlib.md5(f.read_bytes()).hexdigest(), "relpath": f.name}
               for f in sorted(folder.iterdir())]
    dep = yaml.safe_load((root / ".hsc/lock.yaml").read_text())["stages"]["folder"]["deps"][0]
    assert dep["md5"] == hashlib.md5(json.dumps(listing, sort_keys=True).encode()).hexdigest() + ".dir"
    assert dep["nfiles"] == len(listing)
    stages.stages_for(params).pop()
    # an edited output is named and its stage re-run (the same content again: the next stage is up to date)
    plan = (root / "plan.csv").read_bytes()
    (root / "plan.csv").write_bytes(plan[: len(plan) // 2])
    lines.clear()
    assert run_pipeline(params, "params.yaml", log=lines.append) == ["plan"]
    assert "[plan] plan.csv changed since the stage wrote it: re-running" in lines
    assert (root / "plan.csv").read_bytes() == plan
    # a missing entry (a stage killed before it finished) re-runs that stage only
    from pipeline.workflow.record import OWN_LOCK, drop_entry

    drop_entry(root / OWN_LOCK, "subjective")
    assert run_pipeline(params, "params.yaml", log=lambda *_: None) == ["subjective"]


def graph_cmd() -> str:
    return "hsc schedule --participants 4 --group R3L5 --out plan.csv"
