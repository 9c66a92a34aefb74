"""The one record of what ran with which inputs, shared by ``hsc run`` and ``dvc repro``: dvc.lock.

A stage is up to date when its entry in the record holds its current command, the params it
reads and the MD5 of every dependency and output, exactly as DVC 3 writes them in
``dvc.lock`` (``hash: md5``; a folder's MD5 is that of the JSON list of its files' MD5s and
relative paths, with ``.dir`` appended; :class:`Hashes` computes them the way dvc-data does).
So ``dvc repro`` then ``hsc run`` has nothing to do, and ``hsc run`` then ``dvc status`` lists
no data stage.

Where the record lives:

* in a DVC project (a ``.dvc`` folder, the ``dvc`` package installed, the default
  ``params.yaml``) it is ``dvc.lock``, written by DVC itself (``dvc commit <stage>``, through
  DVC's Python API, imported only when a stage ran: a no-op ``hsc run`` never imports dvc),
  which also puts a cached output into DVC's cache, as ``dvc repro`` does;
* anywhere else it is ``.hsc/lock.yaml``: the same YAML, written by :func:`own_entry`.

The params an entry records are those the stage used: ``hsc run`` loads params.yaml once and
hands the same values to every stage; a stage is recorded only when the file's sections it
reads still hold those values (else its entry is dropped, and the next run redoes it). Before a
stage starts its entry is dropped, so a run killed in the middle of a stage leaves it unrecorded.

File MD5s are remembered by size and modification time in ``.hsc/md5.json``
(:class:`pipeline.cache.DigestRecord`); the listing of each recorded output folder is kept in
``.hsc/dirs/<md5>.json`` so that a changed folder is reported by the file that changed.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import yaml

from pipeline.cache import DigestRecord, file_md5

LOCK = Path("dvc.lock")
OWN_LOCK = Path(".hsc") / "lock.yaml"
MD5S = Path(".hsc") / "md5.json"
LISTINGS = Path(".hsc") / "dirs"
DVC_PARAMS = "params.yaml"  # the params file dvc.yaml's `params:` entries refer to
_IGNORED_DIRS = {".git", ".hg", ".dvc"}  # what DVC never looks into (its default ignore list)


def uses_dvc(params_path: str | Path) -> bool:
    """True when the record is dvc.lock: a DVC project, DVC installed, the default params file."""
    import importlib.util

    if os.environ.get("HSC_RECORD") == "own":  # tests: the record of a machine without DVC
        return False
    return (Path(".dvc").is_dir() and Path(params_path).as_posix() == DVC_PARAMS and _scm_or_no_scm()
            and importlib.util.find_spec("dvc") is not None)


def _scm_or_no_scm() -> bool:
    """DVC works in a git repository, or with ``core.no_scm`` (a copy without .git is not a DVC project)."""
    here = Path.cwd().resolve()
    if any((folder / ".git").exists() for folder in (here, *here.parents)):
        return True
    try:
        return re.search(r"no_scm\s*=\s*(true|True)", Path(".dvc/config").read_text()) is not None
    except OSError:
        return False


def lock_path(params_path: str | Path) -> Path:
    return LOCK if uses_dvc(params_path) else OWN_LOCK


def _loader():
    return getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_lock(path: Path) -> dict[str, dict]:
    """The stage entries of a lock file ({} when absent or unreadable)."""
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=_loader())
    except (OSError, yaml.YAMLError, UnicodeDecodeError):
        return {}
    stages = data.get("stages") if isinstance(data, dict) else None
    return stages if isinstance(stages, dict) else {}


def _write_lock(path: Path, stages: dict[str, dict]) -> None:
    from pipeline.io import write_text

    # the C emitter where built: the same text ~4x faster (~95 -> ~21 ms for a 40 kB lock, written twice a stage)
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    write_text(yaml.dump({"schema": "2.0", "stages": stages}, Dumper=dumper, sort_keys=False, width=4096), path)


def drop_entry(path: Path, name: str) -> None:
    """Remove the entry of stage ``name`` (a stage not recorded is not up to date)."""
    stages = read_lock(path)
    if name in stages:
        del stages[name]
        _write_lock(path, stages)


# -- params -------------------------------------------------------------------------------------
_FLOAT = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")


def _same_value(value):
    """A params value as DVC's YAML 1.2 reader sees it: ``1e-3`` is a number (PyYAML reads a string)."""
    if isinstance(value, dict):
        return {k: _same_value(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_same_value(v) for v in value]
    if isinstance(value, str) and _FLOAT.match(value) and any(c in value for c in ".eE"):
        return float(value)
    return value


def used_sections(params, names) -> dict:
    """The params sections ``names`` as the run uses them: the file's own text of each section
    (what DVC records); a section absent from the file: its defaults."""
    raw = getattr(params, "raw", None) or {}
    return {n: raw[n] if raw.get(n) else getattr(params, n).model_dump(mode="json") for n in names}


def raw_sections(params, names) -> dict:
    """The sections ``names`` as the file ``params`` was read from wrote them (None: absent)."""
    raw = getattr(params, "raw", None) or {}
    return {n: raw.get(n) or None for n in names}


def file_sections(params_path: str | Path, names) -> dict | None:
    """The sections ``names`` as the params file holds them now (None: absent; all None: no
    file, every section on its defaults), or None when it cannot be read."""
    from pipeline.config import read_yaml

    path = Path(params_path)
    if not path.exists():
        return {n: None for n in names}
    try:
        raw = read_yaml(path.read_text(encoding="utf-8"), params_path) or {}
    except Exception:  # noqa: BLE001 - any doubt: not the values used
        return None
    return {n: raw.get(n) or None for n in names} if isinstance(raw, dict) else None


def same_params(a: dict | None, b: dict | None) -> bool:
    return a is not None and b is not None and _same_value(a) == _same_value(b)


# -- hashes -------------------------------------------------------------------------------------
class Hashes:
    """DVC's MD5s of files and folders for one ``hsc run`` (folders hashed once until a stage runs)."""

    def __init__(self):
        self.files = DigestRecord(MD5S, hasher=file_md5)
        self.entries: dict[str, dict | None] = {}
        self.listings: dict[str, dict[str, str]] = {}

    def _listing(self, folder: str) -> tuple[dict[str, str], int]:
        found: dict[str, str] = {}
        size = 0
        cut = len(folder.rstrip("/")) + 1

        def walk(path: str) -> None:
            nonlocal size
            with os.scandir(path) as entries:
                for entry in entries:
                    if entry.is_dir():
                        if entry.name not in _IGNORED_DIRS:
                            walk(entry.path)
                    elif entry.is_file():
                        st = entry.stat()
                        found[entry.path[cut:].replace(os.sep, "/")] = self.files.digest(entry.path, st)
                        size += st.st_size

        walk(folder)
        return found, size

    def entry(self, path: str) -> dict | None:
        """The lock-file entry DVC would write for ``path`` (None: it does not exist)."""
        if path in self.entries:
            return self.entries[path]
        if os.path.isdir(path):
            files, size = self._listing(path)
            listing = [{"md5": files[rel], "relpath": rel} for rel in sorted(files)]
            md5 = hashlib.md5(json.dumps(listing, sort_keys=True).encode("utf-8")).hexdigest() + ".dir"
            self.listings[md5] = files
            entry = {"path": path, "hash": "md5", "md5": md5, "size": size, "nfiles": len(files)}
        elif os.path.isfile(path):
            entry = {"path": path, "hash": "md5", "md5": self.files.digest(path), "size": os.path.getsize(path)}
        else:
            entry = None
        self.entries[path] = entry
        return entry

    def md5(self, path: str) -> str:
        entry = self.entry(path)
        return entry["md5"] if entry else "absent"

    def forget(self) -> None:
        """A stage ran: what it wrote must be hashed anew."""
        self.entries.clear()

    def keep_listing(self, md5: str) -> None:
        """Keep the file list of a recorded output folder (to name what changed in it later)."""
        files = self.listings.get(md5)
        target = LISTINGS / f"{md5}.json"
        if files is not None and not target.exists():
            from pipeline.io import write_json

            write_json(files, target)

    def save(self) -> None:
        self.files.save()


def _changed_in_folder(path: str, recorded_md5: str, hashes: Hashes) -> list[str]:
    """The files of output folder ``path`` that differ from the recorded listing, when it is kept."""
    try:
        before = json.loads((LISTINGS / f"{recorded_md5}.json").read_text())
    except (OSError, ValueError):
        return []
    now = hashes.listings.get(hashes.md5(path), {})
    problems = []
    for rel, md5 in before.items():
        if rel not in now:
            problems.append(f"{path}/{rel} missing since the stage wrote it")
        elif now[rel] != md5:
            problems.append(f"{path}/{rel} changed since the stage wrote it")
    problems += [f"{path}/{rel} appeared since the stage ran" for rel in now if rel not in before]
    return problems


def stage_outputs(stage) -> list[str]:
    """Every output path of a stage as dvc.lock lists them (outs, metrics, plots)."""
    return [*stage.outs, *stage.metrics, *(p for p, _ in stage.plots)]


def problems(stage, entry: dict | None, used: dict, params_path: str, hashes: Hashes) -> list[str]:
    """Why ``stage`` is not up to date (empty: it is), one phrase each, outputs first."""
    if not entry:
        return ["not recorded as run"]
    found: list[str] = []
    recorded_outs = {o.get("path"): o.get("md5") for o in entry.get("outs") or [] if isinstance(o, dict)}
    for out in stage_outputs(stage):
        now, was = hashes.md5(out), recorded_outs.get(out)
        if now == was:
            continue
        if was is None:
            found.append(f"{out} not recorded")
        elif now == "absent":
            found.append(f"{out} missing since the stage wrote it")
        else:
            found += _changed_in_folder(out, was, hashes) or [f"{out} changed since the stage wrote it"]
    if entry.get("cmd") != stage.cmd:
        found.append("its command changed")
    recorded_deps = {d.get("path"): d.get("md5") for d in entry.get("deps") or [] if isinstance(d, dict)}
    for dep in stage.all_deps():
        if hashes.md5(dep) != recorded_deps.get(dep):
            found.append(f"{dep} changed")
    recorded_params = (entry.get("params") or {}).get(Path(params_path).as_posix(), {}) if stage.params else {}
    for name in stage.params:
        if not same_params({name: recorded_params.get(name)}, {name: used.get(name)}):
            found.append(f"params '{name}' changed")
    return found


def own_entry(stage, used: dict, params_path: str, hashes: Hashes) -> dict:
    """The entry DVC would write for ``stage`` in dvc.lock (for .hsc/lock.yaml)."""
    entry: dict = {"cmd": stage.cmd}
    deps = [hashes.entry(d) for d in stage.all_deps()]
    if deps:
        entry["deps"] = [d for d in deps if d is not None]
    if stage.params:
        entry["params"] = {Path(params_path).as_posix(): {n: used[n] for n in stage.params}}
    outs = [hashes.entry(o) for o in sorted(stage_outputs(stage))]
    if outs:
        entry["outs"] = [o for o in outs if o is not None]
    return entry


def record(stage, params, params_path: str, hashes: Hashes, log=print) -> bool:
    """Record that ``stage`` ran with params ``used`` (True) -- unless the params file no longer
    holds them (False: its entry is dropped, the next run redoes it)."""
    used = used_sections(params, stage.params)
    path = lock_path(params_path)
    if stage.params and not same_params(file_sections(params_path, stage.params), raw_sections(params, stage.params)):
        drop_entry(path, stage.name)
        log(f"[{stage.name}] {params_path} changed while the run went on: not recorded, the next run redoes it")
        return False
    if path == LOCK:
        _dvc_commit(stage.name)
        entry = read_lock(LOCK).get(stage.name)
        # the file may have changed again while DVC read it: keep an entry only under the values used
        recorded = (entry or {}).get("params", {}).get(DVC_PARAMS, {})
        if entry is None or (stage.params and not same_params(recorded, {n: used[n] for n in stage.params})):
            drop_entry(LOCK, stage.name)
            log(f"[{stage.name}] {params_path} changed while the run went on: not recorded, the next run redoes it")
            return False
    else:
        stages = read_lock(OWN_LOCK)
        stages[stage.name] = own_entry(stage, used, params_path, hashes)
        _write_lock(OWN_LOCK, stages)
    for out in stage_outputs(stage):
        entry = hashes.entry(out)
        if entry and entry.get("nfiles") is not None:
            hashes.keep_listing(entry["md5"])
    return True


def _dvc_commit(name: str) -> None:
    """``dvc commit --force <stage>``, through DVC's Python API (imported here only)."""
    import logging

    os.environ.setdefault("DVC_NO_ANALYTICS", "1")
    from dvc.repo import Repo

    logging.getLogger("dvc").setLevel(logging.WARNING)  # not "Updating lock file" per stage
    with Repo(".") as repo:
        repo.commit(name, force=True)
