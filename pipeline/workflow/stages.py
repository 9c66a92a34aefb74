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

from pipeline.cache import DigestRecord, file_digest
from pipeline.errors import PipelineError
from pipeline.workflow.paths import CODE_STAMPS

#: Stage packages in pipeline order; each has a ``step.py`` with ``declare(params)``.
STAGE_PACKAGES = ["synth", "ingest", "segment", "classify", "hcr", "metrics", "objective", "subjective", "sim", "sensitivity", "report"]


@dataclass(frozen=True)
class Stage:
    name: str
    cmd: str  # an ``hsc`` command line
    deps: tuple[str, ...]
    params: tuple[str, ...]
    outs: tuple[str, ...]
    description: str = ""
    code: tuple[str, ...] = ()  # dotted package modules whose code the stage runs
    always_changed: bool = False
    # DVC metrics / plots files the stage writes (not cached; `dvc metrics diff`, `dvc plots diff`);
    # plots: (path, {x:, y:, template:, title:...}) pairs
    metrics: tuple[str, ...] = ()
    plots: tuple[tuple[str, dict], ...] = ()
    # outputs DVC does not cache (`cache: false`): large per-run intermediates, rebuilt from the
    # raw data by the stage (docs/DEVELOPING.md); every other output is cached by DVC
    uncached: tuple[str, ...] = ()

    @property
    def code_stamp(self) -> str:
        return f"{CODE_STAMPS}/{self.name}.json"

    def all_deps(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys([*((self.code_stamp,) if self.code else ()), *self.deps]))


def _module_files(module: str) -> list[Path]:
    """The source files of a module or package of the installed ``pipeline``, found on disk
    (without importing it or its parent packages: the runner's start-up path stays light)."""
    import pipeline

    parts = module.split(".")
    if parts[0] == "pipeline":
        base = Path(pipeline.__file__).resolve().parent.joinpath(*parts[1:])
    else:  # another package (a plug-in stage): ask the import system where it is
        spec = importlib.util.find_spec(module)
        if spec is None or spec.origin is None:
            raise PipelineError(f"stage code module {module!r} not found", hint="install it or fix the stage's declaration")
        origin = Path(spec.origin)
        base = origin.parent if spec.submodule_search_locations else origin.with_suffix("")
    if base.is_dir() and (base / "__init__.py").exists():
        return sorted(p for p in base.rglob("*") if p.suffix in (".py", ".j2", ".html", ".css") and "__pycache__" not in p.parts)
    if base.with_suffix(".py").is_file():
        return [base.with_suffix(".py")]
    raise PipelineError(f"stage code module {module!r} not found in the installed package",
                        hint="reinstall hsc-pipeline (pip install -e .) or fix the stage's declaration")


def code_digest(modules: tuple[str, ...], digests: DigestRecord | None = None) -> str:
    """Digest of the source of ``modules`` (and the package version). File digests come from
    ``digests`` (by path, size and modification time), so an unchanged file is not re-read."""
    from pipeline import __version__

    h = hashlib.sha256(__version__.encode())
    for module in modules:
        for path in _module_files(module):
            h.update(f"{module}:{path.name}".encode())
            h.update((digests.digest(path) if digests is not None else file_digest(path)).encode())
    return h.hexdigest()


def _code_stage(stages: list[Stage]) -> Stage:
    stamps = tuple(s.code_stamp for s in stages if s.code)
    return Stage(
        "code", "hsc code-stamps", deps=(), params=(), outs=stamps, uncached=stamps,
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


def write_code_stamps(params, digests: DigestRecord | None = None) -> list[Path]:
    """Write ``.hsc/code/<stage>.json`` for every stage, rewriting only those whose content changed."""
    from pipeline import __version__
    from pipeline.io import write_text

    own = digests is None
    digests = DigestRecord(DIGESTS) if own else digests
    written = []
    for stage in stages_for(params)[1:]:
        if not stage.code:
            continue
        text = json.dumps({"stage": stage.name, "version": __version__, "modules": list(stage.code),
                           "code": code_digest(stage.code, digests)}, indent=1) + "\n"
        path = Path(stage.code_stamp)
        if not path.exists() or path.read_text() != text:
            write_text(text, path)
        written.append(path)
    if own:
        digests.save()
    return written


def stage_by_name(name: str, params) -> Stage:
    stages = stages_for(params)
    for s in stages:
        if s.name == name:
            return s
    raise PipelineError(f"no stage named {name!r} in this experiment", hint=f"stages: {', '.join(s.name for s in stages)}")


# -- dvc.yaml ---------------------------------------------------------------------------------
def dvc_yaml(params) -> str:
    """The text of dvc.yaml for the experiment: outputs cached by DVC (a revision's tables, figures and
    report come back with ``dvc checkout`` / ``dvc exp apply``) except a stage's ``uncached`` ones;
    metrics and plots files ``cache: false``, kept by git (``dvc metrics diff`` reads them from a revision)."""
    stages = {}
    for s in stages_for(params):
        entry: dict = {"desc": s.description, "cmd": s.cmd}
        deps = list(s.all_deps())
        if deps:
            entry["deps"] = deps
        if s.params:
            entry["params"] = list(s.params)
        entry["outs"] = [{o: {"cache": False}} if o in s.uncached else o for o in s.outs]
        if s.metrics:
            entry["metrics"] = [{m: {"cache": False}} for m in s.metrics]
        if s.plots:
            entry["plots"] = [{path: {"cache": False, **props}} for path, props in s.plots]
        if s.always_changed:
            entry["always_changed"] = True
        stages[s.name] = entry
    header = ("# Generated by `hsc dvc-yaml` from the stage declarations (pipeline/<stage>/step.py) and params.yaml's\n"
              "# experiment and design sections -- regenerate it after changing those, do not edit it.\n")
    # never sorted: the stages in run order, each stage's keys in the order written above
    # (tests/workflow/test_project_yaml_order.py)
    return header + yaml.safe_dump({"stages": stages}, sort_keys=False, width=120)


# -- hsc run ----------------------------------------------------------------------------------
#
# The record of what ran is dvc.lock in a DVC project, .hsc/lock.yaml elsewhere
# (pipeline.workflow.record): a stage is up to date when its entry holds its command, the params
# it reads and the MD5 of every dependency and output as they are now. A stage's entry is dropped
# before it starts and written only when it succeeded, so a run killed (SIGKILL, Ctrl-C, power
# loss) in the middle of a stage leaves it unrecorded and the next ``hsc run`` re-runs it; a
# truncated, edited, removed or added output file is named and its stage re-runs.

DIGESTS = Path(".hsc") / "digests.json"  # blake2b digests of the package's code files (code stamps)


def run_pipeline(params, params_path: str, only: list[str] | None = None, force: bool = False,
                 log=print) -> list[str]:
    """Run the stages in order (all, or ``only`` those named); returns the names that ran.

    ``params`` is read once, by the caller, and handed to every stage: each stage runs on
    those values and is recorded under them (never under a params file changed meanwhile).
    A stage is skipped when :func:`pipeline.workflow.record.problems` finds nothing. Otherwise
    its entry is dropped, the stage runs and, only if it succeeds, it is recorded. A failing
    stage stops the run and leaves every earlier output in place; its own outputs are the
    previous ones (all writes are atomic) and it has no entry, so the next run tries it again.
    """
    from pipeline.workflow import record as rec
    from pipeline.workflow.failed import clear_failed

    hashes = rec.Hashes()
    lock = rec.lock_path(params_path)
    entries = rec.read_lock(lock)
    ran = []
    selected = [s for s in stages_for(params) if not only or s.name in only or s.name == "code"]
    code_digests = DigestRecord(DIGESTS)
    try:
        for stage in selected:
            used = rec.used_sections(params, stage.params)
            if stage.name == "code":
                write_code_stamps(params, code_digests)  # a stamp is rewritten only when that stage's code changed
                if rec.problems(stage, entries.get("code"), used, params_path, hashes):
                    rec.record(stage, params, params_path, hashes, log)
                continue
            problems = [] if not force else ["--force"]
            problems = problems or rec.problems(stage, entries.get(stage.name), used, params_path, hashes)
            if not problems:
                log(f"[{stage.name}] up to date")
                clear_failed(stage.name)
                continue
            if entries.get(stage.name) is not None and not force:
                more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
                log(f"[{stage.name}] {problems[0]}{more}: re-running")
            rec.drop_entry(lock, stage.name)  # not complete until it says so again
            _run_stage(stage, params, params_path, log)
            hashes.forget()
            rec.record(stage, params, params_path, hashes, log)
            ran.append(stage.name)
    finally:
        hashes.save()
        code_digests.save()
    return ran


def _run_stage(stage: Stage, params, params_path: str, log) -> None:
    from pipeline.cli import main as hsc_main

    log(f"[{stage.name}] {stage.cmd}")
    t0 = time.perf_counter()
    # the params loaded once for the whole run, not the file again (it may have changed since)
    status = hsc_main(["--params", params_path, *shlex.split(stage.cmd)[1:]], params=params)
    if status != 0:
        raise PipelineError(f"stage '{stage.name}' failed (exit status {status}); earlier outputs are intact",
                            hint="fix the error above and run `hsc run` again: finished stages are not redone")
    log(f"[{stage.name}] done in {time.perf_counter() - t0:.1f} s")
