"""The stage graph of an experiment, assembled from the stages' own declarations.

Each stage package declares its stage next to its code, in ``pipeline/<stage>/step.py``: a
``declare(params)`` function returning a :class:`Stage` (its ``hsc`` command, the files it reads
and writes, the params.yaml sections it reads, the package modules whose code it runs), or None
when the experiment has no use for it (no synthetic data, no manual session, no questionnaires,
simulation disabled). :func:`stages_for` assembles them in :data:`STAGE_PACKAGES` order.
``dvc.yaml`` is generated from the same list (``hsc dvc-yaml``), and ``hsc run`` executes it
without DVC, skipping a stage whose dependencies, parameters, code and outputs are unchanged
since its last successful run.

A stage depends on the installed package, not on source paths (a project made by ``hsc init``
has none): the first stage, ``code``, writes one stamp per stage (``.hsc/code/<stage>.json``:
the package version and a digest of the stage's modules), and every stage depends on its stamp,
so a code change re-runs what it touches under ``hsc run`` and ``dvc repro`` alike.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import shlex
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from pipeline.cache import content_key, file_digests
from pipeline.errors import PipelineError
from pipeline.io import write_json
from pipeline.workflow.paths import CODE_STAMPS

#: Stage packages in pipeline order; each has a ``step.py`` with ``declare(params)``.
STAGE_PACKAGES = ["synth", "ingest", "segment", "classify", "hcr", "metrics", "objective", "subjective", "sim", "report"]


@dataclass(frozen=True)
class Stage:
    name: str
    cmd: str  # an ``hsc`` command line
    deps: tuple[str, ...]
    params: tuple[str, ...]
    outs: tuple[str, ...]
    persist: tuple[str, ...] = ()  # outputs kept between runs (per-run caches)
    description: str = ""
    code: tuple[str, ...] = ()  # dotted package modules whose code the stage runs
    always_changed: bool = False
    # DVC metrics / plots files the stage writes (not cached; `dvc metrics diff`, `dvc plots diff`);
    # plots: (path, {x:, y:, template:, title:...}) pairs
    metrics: tuple[str, ...] = ()
    plots: tuple[tuple[str, dict], ...] = ()

    @property
    def code_stamp(self) -> str:
        return f"{CODE_STAMPS}/{self.name}.json"

    def all_deps(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys([*((self.code_stamp,) if self.code else ()), *self.deps]))


def _module_files(module: str) -> list[Path]:
    """The source files of a module or package of the installed ``pipeline`` (without importing it)."""
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise PipelineError(f"stage code module {module!r} not found in the installed package",
                            hint="reinstall hsc-pipeline (pip install -e .) or fix the stage's declaration")
    origin = Path(spec.origin)
    if spec.submodule_search_locations:
        return sorted(p for p in origin.parent.rglob("*") if p.suffix in (".py", ".j2", ".html", ".css") and "__pycache__" not in p.parts)
    return [origin]


def code_digest(modules: tuple[str, ...]) -> str:
    """Digest of the source of ``modules`` (and the package version)."""
    from pipeline import __version__

    h = hashlib.sha256(__version__.encode())
    for module in modules:
        for path in _module_files(module):
            h.update(f"{module}:{path.name}".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def _code_stage(stages: list[Stage]) -> Stage:
    return Stage(
        "code", "hsc code-stamps", deps=(), params=(), outs=tuple(s.code_stamp for s in stages if s.code),
        description="record the installed package version and a digest of each stage's code (a change re-runs that stage)",
        always_changed=True,
    )


def stages_for(params) -> list[Stage]:
    """The stage graph of the experiment that ``params`` describes, in run order."""
    stages = []
    for package in STAGE_PACKAGES:
        stage = importlib.import_module(f"pipeline.{package}.step").declare(params)
        if stage is not None:
            stages.append(stage)
    return [_code_stage(stages), *stages]


def write_code_stamps(params) -> list[Path]:
    """Write ``.hsc/code/<stage>.json`` for every stage, rewriting only those whose content changed."""
    from pipeline import __version__
    from pipeline.io import write_text

    written = []
    for stage in stages_for(params)[1:]:
        if not stage.code:
            continue
        text = json.dumps({"stage": stage.name, "version": __version__, "modules": list(stage.code),
                           "code": code_digest(stage.code)}, indent=1) + "\n"
        path = Path(stage.code_stamp)
        if not path.exists() or path.read_text() != text:
            write_text(text, path)
        written.append(path)
    return written


def stage_by_name(name: str, params) -> Stage:
    stages = stages_for(params)
    for s in stages:
        if s.name == name:
            return s
    raise PipelineError(f"no stage named {name!r} in this experiment", hint=f"stages: {', '.join(s.name for s in stages)}")


# -- dvc.yaml ---------------------------------------------------------------------------------
def dvc_yaml(params) -> str:
    """The text of dvc.yaml for the experiment (outputs not cached: they are rebuilt, not versioned)."""
    stages = {}
    for s in stages_for(params):
        entry: dict = {"desc": s.description, "cmd": s.cmd}
        deps = list(s.all_deps())
        if deps:
            entry["deps"] = deps
        if s.params:
            entry["params"] = list(s.params)
        entry["outs"] = [
            {o: {"cache": False, **({"persist": True} if o in s.persist else {})}} for o in s.outs
        ]
        if s.metrics:
            entry["metrics"] = [{m: {"cache": False}} for m in s.metrics]
        if s.plots:
            entry["plots"] = [{path: {"cache": False, **props}} for path, props in s.plots]
        if s.always_changed:
            entry["always_changed"] = True
        stages[s.name] = entry
    header = ("# Generated by `hsc dvc-yaml` from the stage declarations (pipeline/<stage>/step.py) and params.yaml's\n"
              "# experiment and design sections -- regenerate it after changing those, do not edit it.\n")
    return header + yaml.safe_dump({"stages": stages}, sort_keys=False, width=120)


# -- hsc run ----------------------------------------------------------------------------------
STAMPS = Path(".hsc") / "stamps.json"
DIGESTS = Path(".hsc") / "digests.json"


def _path_digest(path: Path) -> str:
    """Content digest of a file or a folder (its files' names and digests)."""
    if path.is_file():
        return file_digests([path], DIGESTS)[0]
    if path.is_dir():
        files = sorted(p for p in path.rglob("*") if p.is_file() and not any(part.startswith(".") for part in p.relative_to(path).parts))
        digests = file_digests(files, DIGESTS)
        return content_key([(str(p.relative_to(path)), d) for p, d in zip(files, digests)])
    return "absent"


def stage_key(stage: Stage, params) -> str:
    sections = {name: getattr(params, name).model_dump(mode="json") for name in stage.params}
    if stage.always_changed:
        return f"always {time.time_ns()}"
    deps = {d: _path_digest(Path(d)) for d in stage.all_deps()}
    return content_key(stage.cmd, sections, deps)


def run_pipeline(params, params_path: str, only: list[str] | None = None, force: bool = False,
                 log=print) -> list[str]:
    """Run the stages in order (all, or ``only`` those named); returns the names that ran.

    A stage is skipped when its key (dependencies' content incl. its code stamp, its params
    sections, its command) equals the key of its last successful run and its outputs exist. A failing stage
    stops the run and leaves every earlier output in place; its own outputs are the
    previous ones (all writes are atomic), and its stamp is not updated.
    """
    from pipeline.cli import main as hsc_main

    stamps = json.loads(STAMPS.read_text()) if STAMPS.exists() else {}
    ran = []
    selected = [s for s in stages_for(params) if not only or s.name in only or s.name == "code"]
    for stage in selected:
        if stage.name == "code":
            write_code_stamps(params)  # cheap; a stamp is rewritten only when that stage's code changed
            continue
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
            _flag_report(stage.name)
            raise PipelineError(f"stage '{stage.name}' failed (exit status {status}); earlier outputs are intact",
                                hint="fix the error above and run `hsc run` again: finished stages are not redone")
        stamps[stage.name] = key
        write_json(stamps, STAMPS)
        ran.append(stage.name)
        log(f"[{stage.name}] done in {time.perf_counter() - t0:.1f} s")
    return ran



def _flag_report(stage: str, report: str = "reports/index.html") -> None:
    """A failed stage at once puts a banner on the existing report: its numbers are no longer current."""
    from datetime import datetime, timezone

    from pipeline.report.build import mark_report_failed

    mark_report_failed(Path(report), stage, datetime.now(timezone.utc).isoformat(timespec="seconds"),
                       f"fix the error of `hsc {stage}` and run `hsc run`")
