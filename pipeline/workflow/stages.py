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
import os
import shlex
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from pipeline.cache import DigestRecord, content_key, file_digest
from pipeline.errors import PipelineError
from pipeline.io import write_json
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
    """The text of dvc.yaml for the experiment (outputs not cached: they are rebuilt, not versioned)."""
    stages = {}
    for s in stages_for(params):
        entry: dict = {"desc": s.description, "cmd": s.cmd}
        deps = list(s.all_deps())
        if deps:
            entry["deps"] = deps
        if s.params:
            entry["params"] = list(s.params)
        entry["outs"] = [{o: {"cache": False}} for o in s.outs]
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
# A stage is complete only when it says so: when its command succeeds, the runner writes its
# completion record (``.hsc/complete/<stage>.json``) last, with the stage's input key and the
# digest of every output file. The record is deleted before the stage starts, so a run killed
# (SIGKILL, Ctrl-C, power loss) in the middle of a stage leaves no record, and the next
# ``hsc run`` re-runs that stage instead of trusting what it had written so far. A stage is up
# to date only when its record holds the current key and every output is as the record says:
# a truncated, edited, removed or added output file is named and the stage re-runs.

COMPLETE = Path(".hsc") / "complete"
DIGESTS = Path(".hsc") / "digests.json"
RECORD_VERSION = 1


def record_path(stage: Stage) -> Path:
    return COMPLETE / f"{stage.name}.json"


def _visible_files(folder: str) -> list[tuple[str, os.stat_result]]:
    """The files of an output folder (paths under ``folder``, sorted, with their stat), without
    hidden ones (a stage's own bookkeeping, a temporary file of an unfinished write).
    ``os.scandir`` and plain strings: a no-op run lists every run file of the project."""
    found = []
    with os.scandir(folder) as entries:
        for entry in entries:
            if entry.name.startswith("."):
                continue
            if entry.is_dir():
                found += _visible_files(entry.path)
            elif entry.is_file():
                found.append((entry.path, entry.stat()))
    return sorted(found)


class _Digests:
    """Digests of files and folders for one ``hsc run`` (folders listed once until a stage runs)."""

    def __init__(self):
        self.files = DigestRecord(DIGESTS)
        self.folders: dict[str, str] = {}
        self.listed: dict[str, list[tuple[str, os.stat_result]]] = {}

    def _list(self, folder: str) -> list[tuple[str, os.stat_result]]:
        if folder not in self.listed:
            self.listed[folder] = _visible_files(folder)
        return self.listed[folder]

    def path(self, path: Path) -> str:
        """Content digest of a file or a folder (its files' names and digests); "absent"."""
        name = str(path)
        if name in self.folders:
            return self.folders[name]
        if os.path.isfile(name):
            digest = self.files.digest(name)
        elif os.path.isdir(name):
            cut = len(name.rstrip("/")) + 1
            digest = content_key([(f[cut:], self.files.digest(f, st)) for f, st in self._list(name)])
        else:
            digest = "absent"
        self.folders[name] = digest
        return digest

    def outputs(self, stage: Stage) -> dict[str, str]:
        """The digest of every output file of ``stage`` (the files of an output folder one by
        one), and "absent" for a declared output that does not exist."""
        found: dict[str, str] = {}
        for out in stage.outs:
            if os.path.isdir(out):
                for f, st in self._list(out):
                    found[f] = self.files.digest(f, st)
            elif os.path.isfile(out):
                found[out] = self.files.digest(out)
            else:
                found[out] = "absent"
        return found

    def forget(self) -> None:
        """A stage ran: the folders it wrote must be listed anew."""
        self.folders.clear()
        self.listed.clear()


def stage_key(stage: Stage, params, digests: _Digests | None = None) -> str:
    """The stage's input key: its command, its params sections and the content of its dependencies."""
    sections = {name: getattr(params, name).model_dump(mode="json") for name in stage.params}
    if stage.always_changed:
        return f"always {time.time_ns()}"
    digests = digests or _Digests()
    deps = {d: digests.path(Path(d)) for d in stage.all_deps()}
    return content_key(stage.cmd, sections, deps)


def read_record(stage: Stage) -> dict | None:
    """The completion record of ``stage``, None if absent or unreadable."""
    try:
        record = json.loads(record_path(stage).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("version") == RECORD_VERSION else None


def outputs_changed(record: dict, current: dict[str, str]) -> list[str]:
    """One phrase per output file that is not as the stage wrote it, e.g.
    ``data/processed/condition_metrics.csv changed since the stage wrote it``."""
    written = record.get("outputs", {})
    problems = []
    for name, digest in written.items():
        now = current.get(name)
        if now == digest:
            continue
        if now is None or now == "absent":
            problems.append(f"{name} missing since the stage wrote it")
        elif digest == "absent":
            problems.append(f"{name} appeared since the stage ran")
        else:
            problems.append(f"{name} changed since the stage wrote it")
    problems += [f"{name} appeared since the stage ran" for name, d in current.items() if name not in written and d != "absent"]
    return problems


def write_record(stage: Stage, key: str, outputs: dict[str, str]) -> Path:
    """Write the completion record of ``stage`` (atomically; the last thing the stage does)."""
    from datetime import datetime, timezone

    record = {"version": RECORD_VERSION, "stage": stage.name, "key": key,
              "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"), "outputs": outputs}
    return write_json(record, record_path(stage))


def run_pipeline(params, params_path: str, only: list[str] | None = None, force: bool = False,
                 log=print) -> list[str]:
    """Run the stages in order (all, or ``only`` those named); returns the names that ran.

    A stage is skipped when its completion record holds its current key (dependencies'
    content incl. its code stamp, its params sections, its command) and every output file
    has the digest the record gives it. Otherwise the record is deleted, the stage runs and,
    only if it succeeds, a new record is written. A failing stage stops the run and leaves
    every earlier output in place; its own outputs are the previous ones (all writes are
    atomic) and it has no record, so the next run tries it again.
    """
    digests = _Digests()
    ran = []
    selected = [s for s in stages_for(params) if not only or s.name in only or s.name == "code"]
    try:
        for stage in selected:
            if stage.name == "code":
                write_code_stamps(params, digests.files)  # a stamp is rewritten only when that stage's code changed
                continue
            key = stage_key(stage, params, digests)
            record = None if force else read_record(stage)
            if record is not None and record.get("key") == key:
                problems = outputs_changed(record, digests.outputs(stage))
                if not problems:
                    log(f"[{stage.name}] up to date")
                    continue
                more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
                log(f"[{stage.name}] {problems[0]}{more}: re-running")
            _run_stage(stage, params_path, log)
            digests.forget()
            write_record(stage, key, digests.outputs(stage))
            ran.append(stage.name)
    finally:
        digests.files.save()
    return ran


def _run_stage(stage: Stage, params_path: str, log) -> None:
    from pipeline.cli import main as hsc_main

    record_path(stage).unlink(missing_ok=True)  # not complete until it says so again
    log(f"[{stage.name}] {stage.cmd}")
    t0 = time.perf_counter()
    status = hsc_main(["--params", params_path, *shlex.split(stage.cmd)[1:]])
    if status != 0:
        _flag_report(stage.name)
        raise PipelineError(f"stage '{stage.name}' failed (exit status {status}); earlier outputs are intact",
                            hint="fix the error above and run `hsc run` again: finished stages are not redone")
    log(f"[{stage.name}] done in {time.perf_counter() - t0:.1f} s")


def _flag_report(stage: str, report: str = "reports/index.html") -> None:
    """A failed stage at once puts a banner on the existing report: its numbers are no longer current."""
    from datetime import datetime, timezone

    from pipeline.report.banner import mark_report_failed

    mark_report_failed(Path(report), stage, datetime.now(timezone.utc).isoformat(timespec="seconds"),
                       f"fix the error of `hsc {stage}` and run `hsc run`")
