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
from dataclasses import dataclass
from pathlib import Path

import yaml

from pipeline.cache import DigestRecord, file_digest
from pipeline.errors import PipelineError
from pipeline.workflow.paths import CODE_STAMPS

DIGESTS = Path(".hsc") / "digests.json"  # blake2b digests of the package's code files (code stamps)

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
