"""A no-op ``hsc run`` without loading params.yaml: the run plan kept in ``.hsc/runplan.json``.

Validating params.yaml (pydantic, ~30 section models) and assembling the stage graph cost
about half a second, more than everything else a no-op run does. Neither depends on anything
but the text of params.yaml and the package's code, so after a full ``hsc run`` has loaded
them it keeps what the up-to-date check needs (:func:`save_plan`): per stage its command,
dependencies, outputs and the JSON of its params sections, the expected code stamps, the
text of dvc.yaml and the defaults note, under a key over the params file's bytes, the package
version and every source file of the package (by size and modification time,
:class:`pipeline.cache.DigestRecord`).

:func:`try_noop_run` then answers "is everything up to date?" with the same checks as
:func:`pipeline.workflow.stages.run_pipeline` (the same stage keys, the same completion
records, the same output digests) and prints what the full run would print. It never
decides that a stage must run: at the first stage that is not up to date, a code stamp or a
dvc.yaml that would be rewritten, an unknown stage name or any doubt (no plan, another key,
an unreadable file) it returns False without having printed or written anything but the
digest record, and the full run takes over. Deleting ``.hsc/runplan.json`` is always safe.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

PLAN = Path(".hsc") / "runplan.json"
PLAN_VERSION = 1
#: ``HSC_RUN_PLAN=0`` neither uses nor keeps the plan (every run loads params.yaml; for benchmarks and doubts).
PLAN_ENV = "HSC_RUN_PLAN"


def plan_enabled() -> bool:
    return os.environ.get(PLAN_ENV, "1") != "0"


def _package_files() -> list[str]:
    """Every source file of the installed ``pipeline`` package (what a stage or config may run)."""
    import pipeline

    root = os.path.dirname(os.path.abspath(pipeline.__file__))
    found = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
        found += [os.path.join(folder, f) for f in sorted(files) if f.endswith((".py", ".j2", ".html", ".css"))]
    return found


def plan_key(params_path: str, digests) -> str | None:
    """Key of the run plan: params file (path and bytes), package version, package sources."""
    from pipeline import __version__

    try:
        params_bytes = Path(params_path).read_bytes()
    except OSError:
        return None
    h = hashlib.blake2b(digest_size=16)
    h.update(f"{PLAN_VERSION}\0{__version__}\0{params_path}\0".encode())
    h.update(hashlib.blake2b(params_bytes, digest_size=16).hexdigest().encode())
    for path in _package_files():
        h.update(f"\0{path}\0{digests.digest(path)}".encode())
    return h.hexdigest()


def _part(value) -> str:
    """The text :func:`pipeline.cache.content_key` hashes for a JSON-able part."""
    return json.dumps(value, sort_keys=True, default=str)


def key_from_parts(parts: list[str]) -> str:
    """:func:`pipeline.cache.content_key` of parts already turned into their JSON text."""
    h = hashlib.blake2b(digest_size=16)
    for text in parts:
        h.update(text.encode())
        h.update(b"\x00")
    return h.hexdigest()


def save_plan(params, params_path: str, digests, note: str | None) -> None:
    """Keep the run plan of ``params`` (loaded from ``params_path``) for the next no-op run."""
    from pipeline.io import write_json
    from pipeline.workflow.stages import dvc_yaml, stages_for

    if not plan_enabled() or not Path(params_path).is_file():
        return
    key = plan_key(params_path, digests)
    if key is None:
        return
    stages = stages_for(params)
    plan = {
        "version": PLAN_VERSION,
        "key": key,
        "note": note,
        "dvc_yaml": dvc_yaml(params),
        "stages": [{"name": s.name, "cmd": s.cmd, "deps": list(s.all_deps()), "outs": list(s.outs),
                    "always_changed": s.always_changed,
                    "sections": _part({n: getattr(params, n).model_dump(mode="json") for n in s.params}),
                    "code": list(s.code), "code_stamp": s.code_stamp if s.code else None}
                   for s in stages],
    }
    try:
        current = json.loads(PLAN.read_text()) if PLAN.exists() else None
    except (OSError, ValueError):
        current = None
    if current != plan and PLAN.parent.is_dir():
        write_json(plan, PLAN)


def try_noop_run(params_path: str, only: list[str] | None, log=print) -> bool:
    """True when the run plan shows every (selected) stage up to date; the run's lines printed."""
    from pipeline.workflow.stages import _Digests, outputs_changed

    if not plan_enabled():
        return False
    try:
        plan = json.loads(PLAN.read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(plan, dict) or plan.get("version") != PLAN_VERSION:
        return False
    digests = _Digests()
    try:
        if plan_key(params_path, digests.files) != plan.get("key"):
            return False
        names = {s["name"] for s in plan["stages"]}
        if only and not set(only) <= names:
            return False  # the full run names the unknown stage
        if os.path.exists("dvc.yaml") and Path("dvc.yaml").read_text() != plan["dvc_yaml"]:
            return False
        from pipeline import __version__
        from pipeline.workflow.stages import COMPLETE, RECORD_VERSION, code_digest

        for stage in plan["stages"][1:]:  # the stamps write_code_stamps would write
            if not stage["code"]:
                continue
            text = json.dumps({"stage": stage["name"], "version": __version__, "modules": stage["code"],
                               "code": code_digest(tuple(stage["code"]), digests.files)}, indent=1) + "\n"
            try:
                if Path(stage["code_stamp"]).read_text() != text:
                    return False
            except OSError:
                return False

        lines = []
        selected = [s for s in plan["stages"] if s["name"] != "code" and (not only or s["name"] in only)]
        for stage in selected:
            if stage["always_changed"]:
                return False
            deps = {d: digests.path(Path(d)) for d in stage["deps"]}
            key = key_from_parts([_part(stage["cmd"]), stage["sections"], _part(deps)])
            try:
                record = json.loads((COMPLETE / f"{stage['name']}.json").read_text())
            except (OSError, ValueError):
                return False
            if not isinstance(record, dict) or record.get("version") != RECORD_VERSION or record.get("key") != key:
                return False

            class _Outs:  # what _Digests.outputs reads of a Stage
                outs = tuple(stage["outs"])

            if outputs_changed(record, digests.outputs(_Outs)):
                return False
            lines.append(f"[{stage['name']}] up to date")
    except (OSError, ValueError, KeyError, TypeError):
        return False
    finally:
        digests.files.save()
    if plan.get("note"):
        log(f"hsc run: {plan['note']}")
    for line in lines:
        log(line)
    total = len(only) if only else len(plan["stages"]) - 1
    log(f"hsc run: 0 of {total} stage(s) ran: nothing to do")
    return True
