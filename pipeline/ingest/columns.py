"""Which columns of a log are read: the names or patterns asked for, each column once, as numpy.

Shared by every log reader (:mod:`pipeline.ingest.readers`) and the JOAN preset
(:mod:`pipeline.ingest.presets`), which the readers call for ``text_format.joan``: kept in a
module of its own, below both, so that neither imports the other back.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pyarrow as pa

from pipeline.errors import PipelineError


def _wanted(columns: Iterable[str] | None, available: list[str]) -> list[str]:
    """The available columns named by ``columns`` (names or glob patterns), each once, in order."""
    if columns is None:
        return list(dict.fromkeys(available))
    have = set(available)
    out: list[str] = []
    for c in dict.fromkeys(columns):
        if c in have:
            out.append(c)
        elif any(ch in c for ch in "*?["):
            out += fnmatch.filter(available, c)
    return list(dict.fromkeys(out))


def check_duplicated(names: list[str], wanted: Iterable[str], file: Path, where: str = "column") -> None:
    """A column that is read and occurs twice in the file is an error (which copy is right is unknown)."""
    wanted = set(wanted)
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen and name in wanted:
            raise PipelineError(
                f"{where} '{name}' occurs twice (positions {seen[name] + 1} and {i + 1}); which one is the channel is unknown",
                file=file, column=name, hint="rename or remove one of the two in the export",
            )
        seen.setdefault(name, i)


def _arrow_to_numpy(col: pa.ChunkedArray) -> np.ndarray:
    if pa.types.is_floating(col.type) or pa.types.is_integer(col.type) or pa.types.is_boolean(col.type):
        return col.cast(pa.float64()).to_numpy()  # nulls -> NaN
    return col.to_numpy(zero_copy_only=False)
