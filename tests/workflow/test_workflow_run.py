"""hsc run: skips what is up to date, and a failing stage leaves earlier outputs intact."""

from pathlib import Path

import pytest

import pipeline.workflow.stages as stages
from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.workflow.stages import Stage, run_pipeline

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


def test_completion_record_holds_the_key_and_every_outputs_digest(toy_graph):
    import json

    from pipeline.cache import file_digest

    root, q = toy_graph
    params = parse_params({})
    lines: list[str] = []
    run_pipeline(params, "params.yaml", log=lines.append)
    record = json.loads((root / ".hsc/complete/plan.json").read_text())
    assert record["stage"] == "plan" and len(record["key"]) == 32
    assert record["outputs"] == {"plan.csv": file_digest(root / "plan.csv")}
    # an edited output is named and its stage re-run (the same content again: the next stage is up to date)
    plan = (root / "plan.csv").read_bytes()
    (root / "plan.csv").write_bytes(plan[: len(plan) // 2])
    lines.clear()
    assert run_pipeline(params, "params.yaml", log=lines.append) == ["plan"]
    assert "[plan] plan.csv changed since the stage wrote it: re-running" in lines
    assert (root / "plan.csv").read_bytes() == plan
    # a missing record (a stage killed before it finished) re-runs that stage only
    (root / ".hsc/complete/subjective.json").unlink()
    assert run_pipeline(params, "params.yaml", log=lambda *_: None) == ["subjective"]
