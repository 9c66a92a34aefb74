"""The stage graph, declared once.

``dvc.yaml`` is generated from :data:`STAGES` (``hsc dvc-yaml``; a test checks the committed
file matches), and ``hsc run`` executes the same stages in the same order without DVC,
skipping a stage whose dependencies, parameters and outputs are unchanged since its last
successful run. Each stage lists exactly the files it reads (``deps``), the params.yaml
sections it reads (``params``) and what it writes (``outs``), so a change re-runs only the
stages it touches. Per-run stages additionally cache per run by content (pipeline.cache), and
figures are redrawn only when their data change (pipeline.figures.render), which is why
those outputs are ``persist``-ent.
"""

from __future__ import annotations

import json
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pipeline.cache import content_key, file_digests
from pipeline.errors import PipelineError
from pipeline.io import write_json


@dataclass(frozen=True)
class Stage:
    name: str
    cmd: str  # an ``hsc`` command line
    deps: tuple[str, ...]
    params: tuple[str, ...]
    outs: tuple[str, ...]
    persist: tuple[str, ...] = ()  # outputs kept between runs (per-run caches)
    description: str = ""
    code: tuple[str, ...] = field(default=())  # package folders whose code the stage runs

    def all_deps(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys([*self.code, *self.deps]))


RUNS = "data/processed/runs"
SYNTH = "data/raw/synthetic"
ADDED = "data/raw/added"
T = "reports/tables"
F = "reports/figures"

STAGES: list[Stage] = [
    Stage(
        "synth", f"hsc synth --out {SYNTH}",
        deps=(), params=("synth", "sim", "road"), outs=(SYNTH,),
        code=("pipeline/synth", "pipeline/sim", "pipeline/classify", "pipeline/hcr", "pipeline/road"),
        description="generate the labelled SYNTHETIC demo experiment (raw logs + manifest)",
    ),
    Stage(
        "ingest", f"hsc ingest {SYNTH}/runs.csv --extra-manifests {ADDED} --out {RUNS}",
        deps=(SYNTH, ADDED), params=("ingest", "road"), outs=(RUNS,), persist=(RUNS,),
        code=("pipeline/ingest", "pipeline/schema.py"),
        description="validate raw logs and convert them to canonical Parquet runs",
    ),
    Stage(
        "segment", f"hsc segment --runs {RUNS} --out data/processed/segments.csv",
        deps=(RUNS,), params=("segment", "road"), outs=("data/processed/segments.csv",),
        persist=("data/processed/segments.csv",),
        code=("pipeline/segment",),
        description="cut every curve into prepositioning and curve phase",
    ),
    Stage(
        "classify", f"hsc classify --runs {RUNS} --out data/processed/curves.csv --figures-dir {F}/classify",
        deps=(RUNS,), params=("classify", "segment", "road"),
        outs=("data/processed/curves.csv", "data/processed/driver_classes.csv", "data/processed/driver_labels.csv",
              "data/processed/reclassification.csv", "data/processed/reclassification_drivers.csv",
              "data/processed/consistency_by_group.csv", f"{F}/classify"),
        persist=("data/processed/curves.csv", f"{F}/classify"),
        code=("pipeline/classify", "pipeline/segment"),
        description="7-class trajectory classification, dominant class and consistency, day-2 reclassification",
    ),
    Stage(
        "hcr", f"hsc hcr --curves data/processed/curves.csv --runs {RUNS} --out-dir data/processed/hcr --figures-dir {F}/hcr "
        "--profiles-cache data/processed/hcr_day1_profiles.parquet",
        deps=(RUNS, "data/processed/curves.csv", "data/processed/driver_classes.csv"),
        params=("hcr", "segment", "road", "sim"), outs=("data/processed/hcr", f"{F}/hcr", "data/processed/hcr_day1_profiles.parquet"),
        persist=("data/processed/hcr", f"{F}/hcr", "data/processed/hcr_day1_profiles.parquet"),
        code=("pipeline/hcr",),
        description="class-average, personalised and centreline reference trajectories",
    ),
    Stage(
        "metrics", f"hsc metrics --runs {RUNS} --out data/processed/curve_metrics.parquet",
        deps=(RUNS,), params=("metrics", "segment", "road"),
        outs=("data/processed/curve_metrics.parquet", "data/processed/curve_conflict_definitions.parquet",
              "data/processed/condition_metrics.csv"),
        persist=("data/processed/curve_metrics.parquet", "data/processed/curve_conflict_definitions.parquet"),
        code=("pipeline/metrics", "pipeline/segment"),
        description="torques, conflicts and driving metrics per curve and phase; per-condition aggregates",
    ),
    Stage(
        "objective", "hsc objective",
        deps=("data/processed/condition_metrics.csv", "data/processed/curve_conflict_definitions.parquet",
              "data/processed/driver_labels.csv", RUNS),
        params=("objective", "stats", "metrics", "segment", "road"),
        outs=(f"{T}/objective_anova.csv", f"{T}/objective_normality.csv", f"{T}/objective_anova_thesis.csv",
              f"{T}/objective_anova_thesis.md", f"{T}/conflict_definitions.csv", f"{F}/objective"),
        # kept while their data are unchanged (pipeline.cache.OutputRecord)
        persist=(f"{T}/objective_anova.csv", f"{T}/objective_normality.csv", f"{T}/objective_anova_thesis.csv",
                 f"{T}/objective_anova_thesis.md", f"{T}/conflict_definitions.csv", f"{F}/objective"),
        code=("pipeline/objective", "pipeline/stats"),
        description="16 mixed ANOVAs of the objective measures; comparison of conflict definitions; figures",
    ),
    Stage(
        "subjective", "hsc subjective --data data/raw/questionnaires.csv --out-dir reports",
        deps=("data/raw/questionnaires.csv",), params=("subjective",),
        outs=(f"{T}/subjective_kruskal.csv", f"{T}/subjective_friedman.csv", f"{T}/subjective_descriptives.csv",
              f"{T}/subjective_reliability.csv", f"{F}/cars.png", f"{F}/cars.pdf",
              f"{F}/satisfaction_usefulness.png", f"{F}/satisfaction_usefulness.pdf"),
        code=("pipeline/subjective", "pipeline/stats"),
        description="CARS and Van der Laan: Kruskal-Wallis, Friedman, reliability, figures (REAL data)",
    ),
    Stage(
        "simulate", "hsc simulate --out-dir reports",
        deps=(), params=("sim",),
        outs=(f"{T}/simulation_conflicts.csv", f"{F}/simulation", f"{F}/simulation_grid.png", f"{F}/simulation_grid.pdf"),
        code=("pipeline/sim", "pipeline/metrics/conflict.py"),
        description="the thesis's 18-scenario offline simulation grid",
    ),
    Stage(
        "report", "hsc report --out reports/index.html",
        deps=("reports/tables", "reports/figures", "data/processed/driver_labels.csv", "data/processed/driver_classes.csv", "params.yaml"),
        params=("report",), outs=("reports/index.html",),
        code=("pipeline/report",),
        description="self-contained HTML report",
    ),
]


def stage_by_name(name: str) -> Stage:
    for s in STAGES:
        if s.name == name:
            return s
    raise PipelineError(f"no stage named {name!r}", hint=f"stages: {', '.join(s.name for s in STAGES)}")


# -- dvc.yaml ---------------------------------------------------------------------------------
def dvc_yaml() -> str:
    """The text of dvc.yaml for :data:`STAGES` (outputs not cached: they are rebuilt, not versioned)."""
    stages = {}
    for s in STAGES:
        entry: dict = {"desc": s.description, "cmd": s.cmd}
        deps = list(s.all_deps())
        if deps:
            entry["deps"] = deps
        entry["params"] = list(s.params)
        entry["outs"] = [
            {o: {"cache": False, **({"persist": True} if o in s.persist else {})}} for o in s.outs
        ]
        stages[s.name] = entry
    header = "# Generated by `hsc dvc-yaml` from pipeline/workflow/stages.py -- edit that file, not this one.\n"
    return header + yaml.safe_dump({"stages": stages}, sort_keys=False, width=120)


# -- hsc run ----------------------------------------------------------------------------------
STAMPS = Path(".hsc") / "stamps.json"
DIGESTS = Path(".hsc") / "digests.json"


def _path_digest(path: Path) -> str:
    """Content digest of a file or a folder (its files' names and digests)."""
    if path.is_file():
        return file_digests([path], DIGESTS)[0]
    if path.is_dir():
        files = sorted(p for p in path.rglob("*") if p.is_file() and not p.name.startswith("."))
        digests = file_digests(files, DIGESTS)
        return content_key([(str(p.relative_to(path)), d) for p, d in zip(files, digests)])
    return "absent"


def stage_key(stage: Stage, params) -> str:
    sections = {name: getattr(params, name).model_dump(mode="json") for name in stage.params}
    deps = {d: _path_digest(Path(d)) for d in stage.all_deps()}
    return content_key(stage.cmd, sections, deps)


def run_pipeline(params, params_path: str, only: list[str] | None = None, force: bool = False,
                 log=print) -> list[str]:
    """Run the stages in order (all, or ``only`` those named); returns the names that ran.

    A stage is skipped when its key (dependencies' content, its params sections, its
    command) equals the key of its last successful run and its outputs exist. A failing stage
    stops the run and leaves every earlier output in place; its own outputs are the
    previous ones (all writes are atomic), and its stamp is not updated.
    """
    from pipeline.cli import main as hsc_main

    stamps = json.loads(STAMPS.read_text()) if STAMPS.exists() else {}
    ran = []
    selected = [s for s in STAGES if not only or s.name in only]
    for stage in selected:
        key = stage_key(stage, params)
        outs_exist = all(Path(o).exists() for o in stage.outs)
        if not force and stamps.get(stage.name) == key and outs_exist:
            log(f"[{stage.name}] up to date")
            continue
        log(f"[{stage.name}] {stage.cmd}")
        t0 = time.perf_counter()
        argv = ["--params", params_path, *shlex.split(stage.cmd)[1:]]
        status = hsc_main(argv)
        if status != 0:
            raise PipelineError(f"stage '{stage.name}' failed (exit status {status}); earlier outputs are intact",
                                hint="fix the error above and run `hsc run` again: finished stages are not redone")
        stamps[stage.name] = key
        write_json(stamps, STAMPS)
        ran.append(stage.name)
        log(f"[{stage.name}] done in {time.perf_counter() - t0:.1f} s")
    return ran


def stages_for(params) -> list[Stage]:
    """The stage graph of the experiment that ``params`` describes (each stage's name, deps, params, outs)."""
    return list(STAGES)
