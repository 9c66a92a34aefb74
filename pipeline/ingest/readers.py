"""Readers of raw simulator logs: CSV, Parquet, MATLAB .mat v5 and v7.3 (HDF5).

Every reader opens the file read-only and returns ``(columns, available)``: the requested
columns that exist, as 1-D arrays by raw column name, and the names of every column the file
has (for error messages). Values are returned as read (numbers or, for CSV/Parquet text,
objects); unit conversion and validation happen in :mod:`pipeline.ingest.validate`.

MATLAB files: a column is a numeric vector, either a top-level variable or a field of a
top-level struct (available under both ``field`` and ``struct.field``). MATLAB stores arrays
column-major, so an HDF5 (v7.3) dataset has its dimensions reversed; vectors are flattened
either way and matrices are transposed back before being rejected as "not a vector".
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from pipeline.errors import PipelineError

CSV_SUFFIXES = (".csv", ".txt", ".tsv")
PARQUET_SUFFIXES = (".parquet", ".pq")
MAT_SUFFIXES = (".mat",)
_MATLAB_NUMERIC = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "logical"}

Columns = dict[str, np.ndarray]


def read_log(path: str | Path, columns: Iterable[str] | None = None, csv_delimiter: str = ",") -> tuple[Columns, list[str]]:
    """Read the ``columns`` (default: all) of a raw log, choosing the reader by file suffix."""
    path = Path(path)
    if not path.is_file():
        raise PipelineError("log file not found", file=path, hint="check the `file` column of runs.csv (paths are relative to it)")
    if path.stat().st_size == 0:
        raise PipelineError("empty file (0 bytes)", file=path, hint="re-export the log from the simulator")
    suffix = path.suffix.lower()
    if suffix in CSV_SUFFIXES:
        return read_csv_log(path, columns, delimiter="\t" if suffix == ".tsv" else csv_delimiter)
    if suffix in PARQUET_SUFFIXES:
        return read_parquet_log(path, columns)
    if suffix in MAT_SUFFIXES:
        import h5py

        if h5py.is_hdf5(path):
            return read_mat73_log(path, columns)
        return read_mat5_log(path, columns)
    raise PipelineError(
        f"unknown log format '{suffix}'", file=path,
        hint=f"logs are CSV ({', '.join(CSV_SUFFIXES)}), Parquet ({', '.join(PARQUET_SUFFIXES)}) or MATLAB (.mat)",
    )


def _wanted(columns: Iterable[str] | None, available: list[str]) -> list[str]:
    if columns is None:
        return list(available)
    have = set(available)
    return [c for c in dict.fromkeys(columns) if c in have]


# -- CSV -----------------------------------------------------------------------------------

def read_csv_log(path: Path, columns: Iterable[str] | None, delimiter: str = ",") -> tuple[Columns, list[str]]:
    """CSV with one header line. Ragged or truncated rows are errors naming the row."""
    with open(path, "rb") as fh:
        header = fh.readline().decode("utf-8-sig", errors="replace").rstrip("\r\n")
    if not header.strip():
        raise PipelineError("no header line (empty file?)", file=path, hint="the first line must name the columns")
    names = [h.strip().strip('"') for h in header.split(delimiter)]
    wanted = _wanted(columns, names)
    parse = pacsv.ParseOptions(delimiter=delimiter)
    read = pacsv.ReadOptions(column_names=names, skip_rows=1)
    try:
        table = pacsv.read_csv(path, read_options=read, parse_options=parse, convert_options=pacsv.ConvertOptions(
            include_columns=wanted, column_types={c: pa.float64() for c in wanted}))
    except pa.ArrowInvalid as err:
        text = str(err)
        if "Expected" in text and "columns" in text:
            row, n_fields = _ragged_row(path, delimiter, len(names))
            raise PipelineError(
                f"row has {n_fields} fields but the header has {len(names)} (truncated or ragged CSV)"
                if row is not None else f"rows of unequal length (truncated or ragged CSV): {text}",
                file=path, row=row, hint="re-export the log; a last line cut short means the export was interrupted",
            ) from None
        if "conversion error" not in text:
            raise PipelineError(f"cannot parse CSV: {text}", file=path, hint="check the file is a CSV log") from None
        # a non-numeric cell: re-read as text so that validation can name its row and value
        table = pacsv.read_csv(path, read_options=read, parse_options=parse, convert_options=pacsv.ConvertOptions(
            include_columns=wanted, column_types={c: pa.string() for c in wanted}))
    return {c: table.column(c).to_numpy() for c in wanted}, names


def _ragged_row(path: Path, delimiter: str, n_fields: int) -> tuple[int | None, int]:
    """First data row (1-based) whose field count differs from the header's (ignores quotes)."""
    data = np.frombuffer(Path(path).read_bytes(), dtype=np.uint8)
    newline = np.flatnonzero(data == ord("\n"))
    ends = np.append(newline, data.size) if data.size and data[-1] != ord("\n") else newline
    is_delim = np.concatenate([[0], np.cumsum(data == ord(delimiter))])
    starts = np.concatenate([[0], ends[:-1] + 1])
    fields = is_delim[ends] - is_delim[starts] + 1
    blank = ends - starts <= (data[np.maximum(ends - 1, 0)] == ord("\r"))
    bad = np.flatnonzero((fields != n_fields) & ~blank)
    bad = bad[bad > 0]  # line 0 is the header
    if not bad.size:
        return None, n_fields
    return int(bad[0]), int(fields[bad[0]])


# -- Parquet -------------------------------------------------------------------------------

def read_parquet_log(path: Path, columns: Iterable[str] | None) -> tuple[Columns, list[str]]:
    try:
        names = pq.read_schema(path).names
        wanted = _wanted(columns, names)
        table = pq.read_table(path, columns=wanted)
    except (OSError, pa.ArrowException) as err:
        raise PipelineError(f"cannot read Parquet: {err}", file=path, hint="the file is damaged or not Parquet; re-export it") from None
    return {c: _arrow_to_numpy(table.column(c)) for c in wanted}, names


def _arrow_to_numpy(col: pa.ChunkedArray) -> np.ndarray:
    if pa.types.is_floating(col.type) or pa.types.is_integer(col.type) or pa.types.is_boolean(col.type):
        return col.cast(pa.float64()).to_numpy()  # nulls -> NaN
    return col.to_numpy(zero_copy_only=False)


# -- MATLAB --------------------------------------------------------------------------------

def _as_vector(arr: np.ndarray) -> np.ndarray | None:
    arr = np.asarray(arr)
    if arr.dtype.kind not in "fiub" or arr.ndim == 0:
        return None
    if arr.ndim > 1 and sum(d > 1 for d in arr.shape) > 1:
        return None  # a matrix, not a channel
    return arr.ravel().astype(float, copy=False)


def read_mat5_log(path: Path, columns: Iterable[str] | None) -> tuple[Columns, list[str]]:
    """MATLAB v5/v7 .mat (scipy.io.loadmat)."""
    from scipy.io import loadmat
    from scipy.io.matlab import mat_struct

    try:
        raw = loadmat(path, squeeze_me=True, struct_as_record=False)
    except (ValueError, TypeError, OSError, NotImplementedError) as err:
        raise PipelineError(f"cannot read MATLAB file: {err}", file=path, hint="save it with `save(..., '-v7')` or '-v7.3'") from None
    found: Columns = {}
    for key, value in raw.items():
        if key.startswith("__"):
            continue
        if isinstance(value, mat_struct):
            for field in value._fieldnames:
                vec = _as_vector(getattr(value, field))
                if vec is not None:
                    found.setdefault(field, vec)
                    found[f"{key}.{field}"] = vec
        else:
            vec = _as_vector(value)
            if vec is not None:
                found[key] = vec
    names = list(found)
    return {c: found[c] for c in _wanted(columns, names)}, names


def read_mat73_log(path: Path, columns: Iterable[str] | None) -> tuple[Columns, list[str]]:
    """MATLAB v7.3 .mat (HDF5): datasets stored transposed (column-major)."""
    import h5py

    def vector(ds: h5py.Dataset) -> np.ndarray | None:
        cls = ds.attrs.get("MATLAB_class", b"double")
        cls = cls.decode() if isinstance(cls, bytes) else str(cls)
        if cls not in _MATLAB_NUMERIC or ds.attrs.get("MATLAB_empty", 0):
            return None
        return _as_vector(np.asarray(ds[()]).T)

    found: Columns = {}
    try:
        with h5py.File(path, "r") as fh:
            for key, obj in fh.items():
                if key.startswith("#"):
                    continue
                if isinstance(obj, h5py.Dataset):
                    vec = vector(obj)
                    if vec is not None:
                        found[key] = vec
                elif isinstance(obj, h5py.Group):
                    for field, sub in obj.items():
                        vec = vector(sub) if isinstance(sub, h5py.Dataset) else None
                        if vec is not None:
                            found.setdefault(field, vec)
                            found[f"{key}.{field}"] = vec
    except OSError as err:
        raise PipelineError(f"cannot read MATLAB v7.3 (HDF5) file: {err}", file=path, hint="the file is damaged; re-export it") from None
    names = list(found)
    return {c: found[c] for c in _wanted(columns, names)}, names
