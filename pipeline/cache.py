"""Content-addressed caching of per-run results.

A per-run result is kept with the key of what it was computed from (the input file's
content, the stage's parameters, the stage's version). A stage recomputes a run only when the
key changed, so adding a participant re-processes that participant's runs and nothing else,
whether the pipeline is run by ``hsc run`` or by ``dvc repro``.

The kept results live in the cache folder (:func:`stage_cache`: ``data/cache/<stage>/`` of the
project, or ``$HSC_CACHE_DIR/<stage>/``), apart from the stage outputs: a stage never trusts its
own earlier output (which may be truncated, edited or half-written by a killed run), the
outputs need no ``persist`` in dvc.yaml, and deleting the cache folder is always safe (the
next run recomputes everything).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from pipeline.io import write_json

_CHUNK = 1 << 20

#: Environment variable naming the cache folder (default ``data/cache`` of the current folder).
CACHE_ENV = "HSC_CACHE_DIR"
DEFAULT_CACHE = "data/cache"


def stage_cache(stage: str, cache_dir: str | Path | None = None) -> Path:
    """The cache folder of ``stage``: ``cache_dir`` if given, else ``$HSC_CACHE_DIR/<stage>``
    or ``data/cache/<stage>`` (relative to the project folder, where ``hsc`` and ``dvc repro``
    run). Never a stage output: it holds content-keyed results only."""
    if cache_dir is not None:
        return Path(cache_dir)
    return Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE) / stage


def file_digest(path: str | Path) -> str:
    """BLAKE2b digest of a file's bytes."""
    return _file_hash(path, hashlib.blake2b(digest_size=16))


def file_md5(path: str | Path) -> str:
    """MD5 of a file's bytes: what DVC 3 records in dvc.lock (``hash: md5``)."""
    return _file_hash(path, hashlib.md5())


def _file_hash(path: str | Path, h) -> str:
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


class DigestRecord:
    """File digests remembered by (absolute path, size, modification time) in a JSON file.

    ``digest(path)`` re-reads a file only when its size or modification time changed since
    its digest was recorded; ``save()`` rewrites the record (atomically) when it changed.
    Files are replaced, not edited in place, by convention (a replaced or edited file gets a
    new modification time), the same assumption make and DVC's state database rely on.
    One record serves many files; entries of files that no longer exist are dropped on save.
    """

    def __init__(self, record: str | Path, hasher=file_digest):
        self.path = Path(record)
        self.hasher = hasher
        try:
            self.known: dict[str, list] = json.loads(self.path.read_text()) if self.path.exists() else {}
        except (OSError, ValueError):
            self.known = {}
        self.changed = False

    def digest(self, path: str | Path, st: os.stat_result | None = None) -> str:
        """The digest of ``path`` (``st``: its ``os.stat``, when the caller has it already)."""
        st = os.stat(path) if st is None else st
        name = os.path.abspath(path)
        entry = self.known.get(name)
        if entry and entry[0] == st.st_size and entry[1] == st.st_mtime_ns:
            return entry[2]
        digest = self.hasher(path)
        self.known[name] = [st.st_size, st.st_mtime_ns, digest]
        self.changed = True
        return digest

    def save(self) -> None:
        if not self.changed:
            return
        self.known = {name: entry for name, entry in self.known.items() if os.path.exists(name)}
        write_json(self.known, self.path)
        self.changed = False


def file_digests(paths: list[Path], record: str | Path) -> list[str]:
    """:func:`file_digest` of each file, re-reading only files whose size or modification time
    changed since their digest was recorded in ``record`` (:class:`DigestRecord`)."""
    digests = DigestRecord(record)
    out = [digests.digest(p) for p in paths]
    digests.save()
    return out


def link_into_place(source: str | Path, target: str | Path) -> Path:
    """Make ``target`` a hard link to ``source`` (a copy where links are impossible), atomically:
    ``target`` is either its previous content or ``source``'s, never half a file. A target
    that already is ``source`` is left alone."""
    import shutil

    from pipeline.io import atomic_path

    source, target = Path(source), Path(target)
    try:
        if os.path.samefile(source, target):
            return target
    except OSError:
        pass
    with atomic_path(target) as tmp:
        tmp.unlink()
        try:
            os.link(source, tmp)
        except OSError:  # another file system, or links not supported
            shutil.copyfile(source, tmp)
    return target


def content_key(*parts: Any) -> str:
    """A key over files (Path objects: their content) and JSON-able values."""
    h = hashlib.blake2b(digest_size=16)
    for part in parts:
        if isinstance(part, Path):
            h.update(file_digest(part).encode())
        else:
            h.update(json.dumps(part, sort_keys=True, default=str).encode())
        h.update(b"\x00")
    return h.hexdigest()


# -- per-run reuse of table rows ---------------------------------------------------------------
#
# A per-run stage (segment, classify, the hcr day-1 profiles, metrics) writes tables whose rows
# carry the content key of the run they came from (column ``run_key``). On the next call the
# rows of every run whose key is unchanged are taken from the previous tables instead of
# being recomputed; the order of the rows is always the order of the runs.

RUN_KEY = "run_key"


def run_source_key(path: str | Path) -> str:
    """What a canonical run was made from: the ingest key stored in its file by ``hsc ingest``
    (raw bytes + run metadata + ingest parameters), or the file's digest when it has none."""
    from pipeline.schema import read_run_meta

    return read_run_meta(path).extra.get("ingest_key") or file_digest(path)


def run_keys(files: list[Path], *parts: Any) -> list[str]:
    """One content key per run file: its :func:`run_source_key` and the stage's ``parts``
    (parameters as JSON-able values, a version constant)."""
    stage = content_key(*parts)
    return [content_key(run_source_key(f), stage) for f in files]


def read_previous(path: str | Path, reader=None) -> Any:
    """``reader(path)`` (default: the pickled DataFrame :func:`write_rows` keeps) if ``path``
    exists and holds a ``run_key`` column, else None (the kept rows are missing, unreadable --
    a truncated file -- or from before keys: everything is recomputed). ``path`` is a file of
    the stage's cache folder, never the stage's own output."""
    path = Path(path)
    if not path.exists():
        return None
    if reader is None:
        import pandas as pd

        reader = pd.read_pickle
    try:
        frame = reader(path)
    except Exception:  # a truncated or foreign file, another pandas: nothing is reused
        return None
    return frame if RUN_KEY in getattr(frame, "columns", ()) else None


def write_rows(frame: Any, path: str | Path) -> Path:
    """Keep a per-run table (with its ``run_key`` column) in the cache folder for the next call,
    atomically; read back by :func:`read_previous`. Pickled, so that every column comes back
    with the dtype it was computed with (a Parquet round trip turns object text columns into
    pandas' string dtype, and the stage's output would then differ in bytes from a fresh one).
    The cache folder is the project's own, never shared (it is not under version control)."""
    from pipeline.io import atomic_path

    with atomic_path(path) as tmp:
        frame.to_pickle(tmp, compression=None)
    return Path(path)


def map_runs_reusing(func, jobs: list[Any], keys: list[str], previous, *, tables: int = 1, workers: int = 0,
                     desc: str = "runs", shared: Any = None, prepare=None, batched: bool = False) -> tuple[list[list[Any]], int]:
    """Per-run tables: ``func(job)`` for runs whose key is new, the previous rows otherwise.

    Parameters
    ----------
    func : picklable ``job -> table`` (``tables=1``) or ``job -> tuple of tables``: one run's
        rows of each table, as a DataFrame or as run rows (``{"meta": ..., "columns": ...}``,
        :func:`stack_rows`; cheaper), or a batched task's :class:`ChunkRowsOfRun`.
    jobs, keys : one job and one content key (:func:`run_keys`) per run, in run order.
    shared : an argument common to every job (``func(job, shared)``; :func:`pipeline.parallel.map_runs`).
    batched : ``func`` takes a list of jobs and returns their results in order (:func:`pipeline.parallel.map_runs`).
    prepare : called once in this process before the workers start, only when a run is computed
        (imports every worker would otherwise repeat; an up-to-date stage skips them).
    previous : the tables of an earlier call (a DataFrame, a tuple of ``tables`` of them in
        ``func``'s order, or None); only tables with a ``run_key`` column are reused from. A run is reused when
        its key is found in every previous table and no other run has the same key.

    Returns
    -------
    ``(parts, n_computed)``: ``parts[i]`` is the list of per-run DataFrames of table ``i``, in
    run order, each with the ``run_key`` column; concatenate them to get the table.
    """
    from collections import Counter

    from pipeline.parallel import map_runs

    prev = None if previous is None else (tuple(previous) if isinstance(previous, (tuple, list)) else (previous,))
    by_key: list[dict[str, Any]] = []
    if prev is not None and len(prev) == tables and all(p is not None and RUN_KEY in p.columns for p in prev):
        # each run's rows as positions in the previous table (not a DataFrame per run: hundreds of
        # slices cost more than the few runs an added participant brings)
        by_key = [p.groupby(RUN_KEY, sort=False).indices for p in prev]
    counts = Counter(keys)
    reuse = [bool(by_key) and counts[k] == 1 and all(k in d for d in by_key) for k in keys]
    todo = [i for i, r in enumerate(reuse) if not r]
    if todo and prepare is not None:
        prepare()
    results = map_runs(func, [jobs[i] for i in todo], workers=workers, desc=desc, shared=shared, batched=batched)
    computed = {i: (tuple(res) if tables > 1 else (res,)) for i, res in zip(todo, results)}
    parts: list[list[Any]] = [[] for _ in range(tables)]
    for i, key in enumerate(keys):
        for t in range(tables):
            if reuse[i]:
                parts[t].append(ReusedRows(prev[t], by_key[t][key]))
            elif isinstance(computed[i][t], dict):
                parts[t].append({**computed[i][t], "key": key})
            elif isinstance(computed[i][t], ChunkRowsOfRun):
                parts[t].append(computed[i][t].keyed(key))
            else:
                parts[t].append(computed[i][t].assign(**{RUN_KEY: key}))
    return parts, len(todo)


class ReusedRows:
    """A run's rows kept from an earlier table: ``table``'s rows at ``positions``."""

    __slots__ = ("table", "positions")

    def __init__(self, table: Any, positions: Any):
        self.table = table
        self.positions = positions

    def __len__(self) -> int:
        return len(self.positions)


class ChunkRows:
    """The run rows of several consecutive runs stacked, as a batched task returns them: one
    array per column for the whole chunk instead of one per run (a chunk's results are pickled
    to the parent and stacked there ~16 times cheaper). Each run's share is a :class:`ChunkRowsOfRun`.
    """

    __slots__ = ("meta", "columns", "offsets")

    def __init__(self, runs: list[dict]):
        import numpy as np

        names = list(runs[0]["columns"]) if runs else []
        lengths = [len(run["columns"][names[0]]) if names else 0 for run in runs]
        self.meta = [run["meta"] for run in runs]
        self.columns = {name: np.concatenate([np.asarray(run["columns"][name]) for run in runs]) for name in names}
        self.offsets = np.concatenate([[0], np.cumsum(lengths, dtype=np.int64)]).astype(np.int64)

    def of_runs(self) -> list[ChunkRowsOfRun]:
        """Each run's rows, in the chunk's order."""
        return [ChunkRowsOfRun(self, k) for k in range(len(self.meta))]


class ChunkRowsOfRun:
    """Run ``index``'s rows of a :class:`ChunkRows` (and, once keyed, its run key)."""

    __slots__ = ("chunk", "index", "key")

    def __init__(self, chunk: ChunkRows, index: int, key: str | None = None):
        self.chunk, self.index, self.key = chunk, index, key

    def keyed(self, key: str) -> ChunkRowsOfRun:
        return ChunkRowsOfRun(self.chunk, self.index, key)


def stack_rows(parts: list[Any]) -> Any:
    """One DataFrame of the per-run parts of :func:`map_runs_reusing`, in order (None if none).

    A part is a DataFrame (a task that returns one), rows reused from an earlier table
    (:class:`ReusedRows`) or a task's *run rows*: ``{"meta": {column: value}, "columns":
    {column: array}, "key": run key}``, the run's metadata as one value each, its rows as
    arrays. Consecutive run rows become one frame (each column concatenated once), and
    consecutive reused rows of one table one ``take``: a DataFrame per run would cost the
    per-run stages more than their computation. Columns: metadata, then the arrays', then
    ``run_key``. A part may also be a :class:`ChunkRowsOfRun`: consecutive runs of one chunk
    are taken as one slice of its arrays.
    """
    import numpy as np
    import pandas as pd

    frames: list[Any] = []
    pending: list[dict] = []
    reused: list[ReusedRows] = []

    def flush_reused() -> None:
        if reused:
            frames.append(reused[0].table.take(np.concatenate([r.positions for r in reused])))
            reused.clear()

    def pieces() -> tuple[list[dict], list[int], list[Any], dict[str, list]]:
        """The pending runs' metadata, lengths and keys, and each column's arrays to concatenate."""
        metas, lengths, keys = [], [], []
        first = pending[0]
        names = list(first.chunk.columns if isinstance(first, ChunkRowsOfRun) else first["columns"])
        arrays: dict[str, list] = {name: [] for name in names}
        i = 0
        while i < len(pending):
            part = pending[i]
            if isinstance(part, ChunkRowsOfRun):
                j = i  # the stretch of runs that follow each other in one chunk
                while (j + 1 < len(pending) and isinstance(pending[j + 1], ChunkRowsOfRun)
                       and pending[j + 1].chunk is part.chunk and pending[j + 1].index == pending[j].index + 1):
                    j += 1
                chunk, lo, hi = part.chunk, part.index, pending[j].index + 1
                metas += chunk.meta[lo:hi]
                lengths += np.diff(chunk.offsets[lo:hi + 1]).tolist()
                keys += [p.key for p in pending[i:j + 1]]
                for name in names:
                    arrays[name].append(chunk.columns[name][chunk.offsets[lo]:chunk.offsets[hi]])
                i = j + 1
                continue
            metas.append(part["meta"])
            lengths.append(len(next(iter(part["columns"].values()))) if part["columns"] else 0)
            keys.append(part["key"])
            for name in names:
                arrays[name].append(np.asarray(part["columns"][name]))
            i += 1
        return metas, lengths, keys, arrays

    def flush() -> None:
        flush_reused()
        if not pending:
            return
        metas, lengths, keys, arrays = pieces()
        columns: dict[str, Any] = {}
        lengths = np.asarray(lengths, dtype=np.int64)
        rows = [m for m, n in zip(metas, lengths) if n]  # a run without rows gives no value
        # a run written without a factor (a manual run made by hand) has it missing: None, the
        # columns in the order of the fullest run's metadata
        names = list(dict.fromkeys([*max(metas, key=len), *(name for m in metas for name in m)]))
        for name in names:
            values = [m.get(name) for m in rows]
            # the dtype run-by-run frames get once concatenated: a run's None makes the column object
            # (a frame of Nones is object), else pandas infers it from the values as from each run's
            # (inferred from one value per run: the types are those of the repeated values)
            per_run = pd.Series(values, dtype=object) if any(v is None for v in values) else pd.Series(values)
            columns[name] = pd.Series(np.repeat(per_run.to_numpy(), lengths[lengths > 0]), dtype=per_run.dtype)
        for name, values in arrays.items():
            columns[name] = np.concatenate(values)
        columns[RUN_KEY] = np.repeat(np.array(keys, dtype=object), lengths)
        frames.append(pd.DataFrame(columns))
        pending.clear()

    for part in parts:
        if isinstance(part, (dict, ChunkRowsOfRun)):
            flush_reused()
            pending.append(part)
        elif isinstance(part, ReusedRows):
            if pending:
                flush()
            if reused and reused[0].table is not part.table:
                flush_reused()
            reused.append(part)
        else:
            flush()
            frames.append(part)
    flush()
    frames = [f for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True) if frames else None


# -- whole outputs kept while their inputs are unchanged -----------------------------------------
#
# Figures and summary tables are functions of a few DataFrames. Their key is the content of
# those inputs (by value) and of the pipeline's code; an output whose key is the one recorded
# when it was written is kept instead of remade (and touched: it is as new as the inputs it
# was checked against).


def _digest(data: bytes) -> str:
    return hashlib.blake2b(data, digest_size=16).hexdigest()


def _value_part(value: Any) -> Any:
    """A JSON-able stand-in for ``value`` that changes whenever its content does."""
    import dataclasses

    import numpy as np
    import pandas as pd

    if isinstance(value, (pd.DataFrame, pd.Series)):
        frame = value.to_frame() if isinstance(value, pd.Series) else value
        try:  # row order counts, the index labels do not (no stage output depends on them)
            body = pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes()
        except TypeError:  # unhashable cells (lists): their text
            body = frame.to_csv(index=False).encode()
        return ["frame", [str(c) for c in frame.columns], [str(d) for d in frame.dtypes], _digest(body)]
    if isinstance(value, np.ndarray):
        return ["array", str(value.dtype), list(value.shape), _digest(np.ascontiguousarray(value).tobytes())]
    if isinstance(value, Path):
        return ["file", file_digest(value)]
    if isinstance(value, (list, tuple)):
        return [_value_part(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _value_part(v) for k, v in value.items()}
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _value_part(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    # a repr (an object's address) would give a key that never matches, or matches wrongly
    raise TypeError(f"cannot key a value of type {type(value).__name__}")


_CODE_KEY: str | None = None


def code_key() -> str:
    """Digest of the pipeline's source: an output made by other code is made anew."""
    global _CODE_KEY
    if _CODE_KEY is None:
        root = Path(__file__).resolve().parent
        files = sorted(root.rglob("*.py"))
        _CODE_KEY = content_key([(str(f.relative_to(root)), file_digest(f)) for f in files])
    return _CODE_KEY


def value_key(*parts: Any) -> str:
    """Content key of values (DataFrames and arrays by value, files by content, configs by
    their fields) and of the pipeline's code (:func:`code_key`)."""
    return content_key(code_key(), _value_part(list(parts)))


def _stat(path: str | Path) -> list[int] | None:
    """[size, modification time in ns] of a file, None if it does not exist."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return [st.st_size, st.st_mtime_ns]


class OutputRecord:
    """Which key each named output of a stage was made from (a JSON file beside them).

    ``current(name, key, files)`` says whether the files exist and were made from ``key``;
    ``keep`` / ``made`` record the outputs of this call; ``close()`` writes the record and
    deletes the files of names recorded before but neither kept nor made now (outputs that
    no longer exist). ``force`` treats every output as not current.
    """

    def __init__(self, path: str | Path, force: bool = False):
        self.path = Path(path)
        self.force = force
        try:
            self.old: dict[str, dict] = json.loads(self.path.read_text()) if self.path.exists() else {}
        except (OSError, ValueError):
            self.old = {}
        self.new: dict[str, dict] = {}
        self.n_kept = 0

    def current(self, name: str, key: str, files: list[Path]) -> bool:
        """Whether every file exists, was made from ``key`` and is as it was written (same size
        and modification time: an edited or truncated file is made anew)."""
        entry = self.old.get(name)
        if self.force or not isinstance(entry, dict) or entry.get("key") != key:
            return False
        stats = entry.get("stats")
        if not isinstance(stats, list) or len(stats) != len(files):
            return False
        return all(_stat(f) == list(s) for f, s in zip(files, stats))

    def keep(self, name: str, key: str, files: list[Path]) -> None:
        for f in files:
            os.utime(f)  # checked against the current inputs: as new as they are
        self.n_kept += 1
        self.made(name, key, files)

    def made(self, name: str, key: str, files: list[Path]) -> None:
        self.new[name] = {"key": key, "files": [str(Path(f).relative_to(self.path.parent)) for f in files],
                          "stats": [_stat(f) for f in files]}

    def close(self) -> None:
        kept = {f for entry in self.new.values() for f in entry["files"]}
        for name in set(self.old) - set(self.new):
            for f in self.old[name].get("files", []) if isinstance(self.old[name], dict) else []:
                if f not in kept:
                    (self.path.parent / f).unlink(missing_ok=True)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_json(dict(sorted(self.new.items())), self.path)


class OutputStore:
    """Outputs kept by content key in a folder of the cache (figures: ``<cache>/figures/<owner>/``).

    ``dvc repro`` deletes a stage's outputs before running it, so the record beside them
    (:class:`OutputRecord`) cannot say they are unchanged; the store can: an output whose key
    is stored is copied into place instead of made again. An output is a ``stem`` with one
    file per ``format`` (a figure's png/pdf, or a stage's table files by name). The last
    :data:`KEEP` versions of each output are kept (a parameter tried and reverted finds its
    outputs again); the store is a cache, deleting it only costs making them again.
    """

    KEEP = 3

    def __init__(self, folder: Path):
        self.folder = folder

    def _file(self, stem: str, key: str, fmt: str) -> Path:
        return self.folder / f"{stem}.{key}.{fmt}"

    def has(self, stem: str, key: str, formats: tuple[str, ...]) -> bool:
        """Whether every file of ``stem`` under ``key`` is stored."""
        return all(self._file(stem, key, fmt).is_file() for fmt in formats)

    def restore(self, stem: str, key: str, formats: tuple[str, ...], targets: list[Path]) -> bool:
        """Copy the stored files of ``stem`` under ``key`` to ``targets`` (one per format); False
        (nothing restored in full) when the store lacks one."""
        import os
        import shutil

        from pipeline.io import atomic_path

        sources = [self._file(stem, key, fmt) for fmt in formats]
        if not all(f.is_file() for f in sources):
            return False
        try:
            for source, target in zip(sources, targets):
                target.parent.mkdir(parents=True, exist_ok=True)
                with atomic_path(target) as tmp:
                    shutil.copyfile(source, tmp)
                os.utime(source)  # recently used: kept by the pruning below
        except OSError:
            return False
        return True

    def keep(self, stem: str, key: str, files: dict[str, bytes]) -> None:
        """Store the file contents ``files`` (format -> bytes) of ``stem`` under ``key``."""
        from pipeline.io import atomic_path

        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            for fmt, data in files.items():
                with atomic_path(self._file(stem, key, fmt)) as tmp:
                    tmp.write_bytes(data)
            import re

            versions: dict[str, float] = {}
            for f in self.folder.glob(f"{stem}.*"):
                # not an output whose stem begins with this one's followed by a dot
                version = re.fullmatch(r"([0-9a-f]{32})\..+", f.name[len(stem) + 1:])
                if version:
                    versions[version[1]] = max(versions.get(version[1], 0.0), f.stat().st_mtime)
            for old in sorted(versions, key=versions.get, reverse=True)[self.KEEP:]:
                for f in self.folder.glob(f"{stem}.{old}.*"):
                    f.unlink(missing_ok=True)
        except OSError:  # the store is only a cache: a full disk here must not fail the stage
            pass
