"""Content-addressed caching of per-run results.

A per-run result is kept with the key of what it was computed from (the input file's
content, the stage's parameters, the stage's version). A stage recomputes a run only when the
key changed, so adding a participant re-processes that participant's runs and nothing else,
whether the pipeline is run by ``hsc run`` or by ``dvc repro`` (whose stage outputs are
declared ``persist: true`` so that the cache survives between runs).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

_CHUNK = 1 << 20


def file_digest(path: str | Path) -> str:
    """BLAKE2b digest of a file's bytes."""
    h = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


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
