"""File output that never leaves partial results behind.

All stage outputs are written through these helpers: the content goes to a temporary file in
the destination folder and is renamed into place only once complete, so a crash or an error
leaves either the previous file or nothing, never half a table.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
from collections.abc import Iterator
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # only for annotations: `hsc run`'s start-up path does not import pandas
    import pandas as pd


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


#: Temporary files of this process not yet renamed into place (removed by a stop signal's handler).
_LIVE_TEMPS: set[Path] = set()


def remove_unfinished_files() -> list[Path]:
    """Delete this process's temporary files that were not renamed into place; returns them.

    Called when a worker is told to stop (SIGTERM, its parent's death): the stage never
    leaves half a file behind, even when a process dies between two Python statements.
    """
    removed = []
    for tmp in list(_LIVE_TEMPS):
        with contextlib.suppress(OSError):
            tmp.unlink()
            removed.append(tmp)
        _LIVE_TEMPS.discard(tmp)
    return removed


def _resource(err: OSError, path: Path):
    """The noted ResourceError ``err`` stands for, or None (then ``err`` propagates as it is)."""
    from pipeline.errors import note_resource_error, resource_error

    found = resource_error(err, path)
    return None if found is None else note_resource_error(found)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    The temporary file is removed on any failure (and by :func:`remove_unfinished_files`). A
    full disk, a read-only folder or a missing permission raises
    :class:`~pipeline.errors.ResourceError` naming ``path``.
    """
    path = Path(path)
    # registered before it exists (then created exclusively, as mkstemp does): a stop signal
    # between creating and registering it would leave the file behind
    tmp_path = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
    _LIVE_TEMPS.add(tmp_path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(tmp_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as err:
        _LIVE_TEMPS.discard(tmp_path)
        found = _resource(err, path)
        if found is None:
            raise
        raise found from err
    try:
        os.close(fd)
        os.chmod(tmp_path, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs should be as readable as any file
        yield tmp_path
        os.replace(tmp_path, path)
    except OSError as err:
        found = _resource(err, path)
        if found is None:
            raise
        raise found from err
    finally:
        with contextlib.suppress(OSError):  # removed before it is forgotten (a stop signal between)
            if tmp_path.exists():
                tmp_path.unlink()
        _LIVE_TEMPS.discard(tmp_path)


def write_csv(df: pd.DataFrame, path: str | Path, **kwargs: Any) -> Path:
    """Write ``df`` as CSV atomically (no index unless asked)."""
    kwargs.setdefault("index", False)
    with atomic_path(path) as tmp:
        df.to_csv(tmp, **kwargs)
    return Path(path)


def write_parquet(df: pd.DataFrame, path: str | Path, **kwargs: Any) -> Path:
    """Write ``df`` as Parquet atomically."""
    kwargs.setdefault("index", False)
    with atomic_path(path) as tmp:
        df.to_parquet(tmp, **kwargs)
    return Path(path)


def write_text(text: str, path: str | Path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(obj: Any, path: str | Path) -> Path:
    return write_text(json.dumps(obj, indent=2, sort_keys=True, default=str) + "\n", path)


def provenance(inputs: list[str | Path], **extra: Any) -> dict[str, Any]:
    """Describe when and from what an output was computed (shown in the report)."""
    return {
        "computed_at": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "inputs": [str(p) for p in inputs],
        **extra,
    }
