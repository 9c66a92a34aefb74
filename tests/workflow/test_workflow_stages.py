"""The stage graph: dvc.yaml is generated from it, and it is consistent."""

from pathlib import Path

import yaml

from pipeline.cli import main
from pipeline.config import section_models
from pipeline.workflow.stages import STAGES, dvc_yaml

ROOT = Path(__file__).resolve().parents[2]


def test_committed_dvc_yaml_is_generated_from_stages():
    assert (ROOT / "dvc.yaml").read_text() == dvc_yaml(), "run `hsc dvc-yaml` and commit dvc.yaml"


def test_stage_params_are_sections_and_code_deps_exist():
    sections = set(section_models())
    for stage in STAGES:
        assert set(stage.params) <= sections, stage.name
        for code in stage.code:
            assert (ROOT / code).exists(), f"{stage.name}: {code} does not exist"


def test_every_dependency_is_an_input_or_an_earlier_output():
    produced: set[str] = set()
    external = {"data/raw/questionnaires.csv", "data/raw/added", "params.yaml"}
    for stage in STAGES:
        for dep in stage.deps:
            ok = dep in external or any(dep == o or dep.startswith(o + "/") or o.startswith(dep + "/") for o in produced)
            assert ok, f"stage {stage.name} depends on {dep}, which no earlier stage writes"
        produced.update(stage.outs)


def test_outputs_do_not_overlap():
    outs = [o for s in STAGES for o in s.outs]
    assert len(outs) == len(set(outs))
    for a in outs:
        for b in outs:
            assert a == b or not b.startswith(a.rstrip("/") + "/"), f"{b} lies inside {a}"


def test_dvc_yaml_parses_with_cmds_for_hsc():
    doc = yaml.safe_load(dvc_yaml())
    assert list(doc["stages"]) == [s.name for s in STAGES]
    assert all(st["cmd"].startswith("hsc ") for st in doc["stages"].values())


def test_run_rejects_unknown_stage(capsys):
    assert main(["run", "nonexistent"]) == 2
    assert "no stage named" in capsys.readouterr().err
