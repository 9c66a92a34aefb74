"""The stage graph: assembled from the stages' declarations and the experiment; dvc.yaml is generated from it."""

from pathlib import Path

import yaml

from pipeline.cli import main
from pipeline.config import load_params, parse_params, section_models
from pipeline.workflow.stages import code_digest, dvc_yaml, stages_for

ROOT = Path(__file__).resolve().parents[2]
DEMO = load_params(ROOT / "params.yaml")


def _names(params) -> list[str]:
    return [s.name for s in stages_for(params)]


def test_committed_dvc_yaml_is_generated_from_stages():
    assert (ROOT / "dvc.yaml").read_text() == dvc_yaml(DEMO), "run `hsc dvc-yaml` and commit dvc.yaml"


def test_stage_params_are_sections_and_code_modules_exist():
    sections = set(section_models())
    for stage in stages_for(DEMO):
        assert set(stage.params) <= sections, stage.name
        if stage.code:
            assert len(code_digest(stage.code)) == 64


def test_graph_follows_the_experiment():
    assert _names(DEMO) == ["code", "synth", "ingest", "segment", "classify", "hcr", "metrics", "objective",
                            "subjective", "simulate", "sensitivity", "report"]
    lab = parse_params({"experiment": {"source": "manifest", "manifest": "data/raw/lab/runs.csv", "questionnaires": None},
                        "design": {"sessions": {"manual": None, "haptic": 1}}, "sim": {"enabled": False}})
    assert _names(lab) == ["code", "ingest", "segment", "metrics", "objective", "report"]
    ingest = stages_for(lab)[1]
    assert "data/raw/lab/runs.csv" in ingest.cmd and "data/raw/lab" in ingest.deps


def test_every_dependency_is_an_input_or_an_earlier_output():
    produced: set[str] = set()
    external = {"data/raw/questionnaires.csv", "data/raw/added"}
    for stage in stages_for(DEMO):
        for dep in stage.all_deps():
            ok = dep in external or any(dep == o or dep.startswith(o + "/") or o.startswith(dep + "/") for o in produced)
            assert ok, f"stage {stage.name} depends on {dep}, which no earlier stage writes"
        produced.update(stage.outs)


def test_outputs_do_not_overlap():
    outs = [o for s in stages_for(DEMO) for o in s.outs]
    assert len(outs) == len(set(outs))
    for a in outs:
        for b in outs:
            assert a == b or not b.startswith(a.rstrip("/") + "/"), f"{b} lies inside {a}"


def test_dvc_yaml_parses_with_cmds_for_hsc():
    doc = yaml.safe_load(dvc_yaml(DEMO))
    assert list(doc["stages"]) == _names(DEMO)
    assert all(st["cmd"].startswith("hsc ") for st in doc["stages"].values())
    assert doc["stages"]["code"]["always_changed"] is True
    assert ".hsc/code/metrics.json" in doc["stages"]["metrics"]["deps"]


def test_code_digest_changes_with_the_code(tmp_path, monkeypatch):
    pkg = tmp_path / "toy_stage_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "compute.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = code_digest(("toy_stage_pkg",))
    assert code_digest(("toy_stage_pkg",)) == before
    (pkg / "compute.py").write_text("X = 2\n")
    assert code_digest(("toy_stage_pkg",)) != before


def test_run_rejects_unknown_stage(capsys):
    assert main(["run", "nonexistent"]) == 2
    assert "no stage named" in capsys.readouterr().err
