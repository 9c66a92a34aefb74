"""Readers of raw simulator logs: text (CSV, whitespace-delimited, .dat), Parquet, MATLAB .mat v5 and v7.3 (HDF5).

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

import dataclasses
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from pipeline.errors import PipelineError, need_extra
from pipeline.ingest.columns import _arrow_to_numpy, _wanted, check_duplicated

CSV_SUFFIXES = (".csv", ".txt", ".tsv", ".dat", ".asc")
PARQUET_SUFFIXES = (".parquet", ".pq")
MAT_SUFFIXES = (".mat",)
_MATLAB_NUMERIC = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "logical"}
#: separators tried by ``csv_delimiter: auto``, in order of preference
AUTO_DELIMITERS = (",", ";", "\t", "|")
_DELIMITER_HINT = "set ingest.csv_delimiter in params.yaml (e.g. ',', ';', whitespace)"

Columns = dict[str, np.ndarray]


@dataclass(frozen=True)
class TextFormat:
    """How a text log is written (the text options of the ``ingest`` section)."""

    delimiter: str = "auto"  # auto, whitespace or one character
    decimal: str = "auto"  # auto, '.' or ','
    units_row: bool | None = None  # None = detected
    column_names: tuple[str, ...] | None = None  # header-less file
    missing_values: tuple[str, ...] = ("", ".", "NaN", "nan", "NA")
    joan: bool = False  # the JOAN data recorder's layout (pipeline.ingest.presets)

    @classmethod
    def from_config(cls, cfg: Any) -> TextFormat:
        return cls(cfg.csv_delimiter, cfg.decimal, cfg.units_row,
                   tuple(cfg.column_names) if cfg.column_names else None, tuple(cfg.missing_values),
                   joan=getattr(cfg, "preset", None) == "joan")


def read_log(path: str | Path, columns: Iterable[str] | None = None, text: TextFormat | str = TextFormat(),
             text_columns: Iterable[str] = ()) -> tuple[Columns, list[str]]:
    """Read the ``columns`` (default: all; glob patterns allowed) of a raw log, choosing the reader by file suffix.

    A MATLAB file is recognised by its content (an HDF5 or MATLAB 5 header), not its name.
    ``text_columns`` are returned as text (not converted to numbers) by the text reader.
    """
    path = Path(path)
    if not isinstance(text, TextFormat):  # a bare delimiter (older callers)
        text = TextFormat(delimiter=text)
    if not path.is_file():
        raise PipelineError("log file not found", file=path, hint="check the `file` column of runs.csv (paths are relative to it)")
    if path.stat().st_size == 0:
        raise PipelineError("empty file (0 bytes)", file=path, hint="re-export the log from the simulator")
    suffix = path.suffix.lower()
    if suffix in CSV_SUFFIXES:
        if suffix == ".tsv" and text.delimiter == "auto":
            text = dataclasses.replace(text, delimiter="\t")
        return read_text_log(path, columns, text, set(text_columns))
    if suffix in PARQUET_SUFFIXES:
        return read_parquet_log(path, columns)
    if suffix in MAT_SUFFIXES:
        if _is_hdf5(path):
            return read_mat73_log(path, columns)
        with open(path, "rb") as fh:
            head = fh.read(128)
        if not head.startswith(b"MATLAB 5.0 MAT-file") and not (len(head) == 128 and head[126:128] in (b"IM", b"MI")):
            raise PipelineError("not a MATLAB file (no MATLAB 5 or HDF5 header)", file=path,
                                hint="save the log from MATLAB with save(..., '-v7') or '-v7.3', or give a text log its own suffix (.csv, .txt, .dat)")
        return read_mat5_log(path, columns)
    raise PipelineError(
        f"unknown log format '{suffix}'", file=path,
        hint=f"logs are text ({', '.join(CSV_SUFFIXES)}), Parquet ({', '.join(PARQUET_SUFFIXES)}) or MATLAB (.mat)",
    )


# -- text (CSV, whitespace-delimited, .dat) --------------------------------------------------

def text_encoding(data: bytes) -> str:
    """The encoding of a text file's bytes: UTF-8 when they decode as it, else cp1252, else latin-1.

    A lab's Windows export (Excel, LabVIEW) is cp1252, in which the units' ``°`` or ``·``
    are single bytes that are not UTF-8; latin-1 decodes any byte, so it is the last resort
    (cp1252 leaves five bytes undefined).

    Parameters
    ----------
    data : bytes
        The file's bytes, or its first lines (a log's header and units are where its text is).

    Returns
    -------
    str
        ``'utf-8'``, ``'cp1252'`` or ``'latin-1'``.
    """
    for encoding in ("utf-8", "cp1252"):
        try:
            data.decode(encoding)
        except UnicodeDecodeError:
            continue
        return encoding
    return "latin-1"


def _first_lines(path: Path, n: int = 6) -> tuple[list[str], str]:
    """The first ``n`` non-blank lines of a text file, decoded, and their encoding (:func:`text_encoding`)."""
    raw_lines: list[bytes] = []
    with open(path, "rb") as fh:
        for raw in fh:
            if raw.strip():
                raw_lines.append(raw)
            if len(raw_lines) >= n:
                break
    encoding = text_encoding(b"".join(raw_lines))
    codec = "utf-8-sig" if encoding == "utf-8" else encoding
    lines = [raw.decode(codec if k == 0 else encoding).rstrip("\r\n") for k, raw in enumerate(raw_lines)]
    return [line for line in lines if line.strip()], encoding


def _split(line: str, delimiter: str) -> list[str]:
    return line.split() if delimiter == "whitespace" else line.split(delimiter)


def detect_delimiter(path: Path, lines: list[str]) -> str:
    """The separator of a text log: the one of :data:`AUTO_DELIMITERS` that splits the header
    and the first data lines into the same number (> 1) of fields, else whitespace if that
    does; none or several is an error naming ``ingest.csv_delimiter``."""
    fits = []
    for d in (*AUTO_DELIMITERS, "whitespace"):
        counts = {len(_split(line, d)) for line in lines}
        if len(counts) == 1 and counts.pop() > 1:
            fits.append(d)
    if not fits:
        n = len(_split(lines[0], ",")) if lines else 0
        raise PipelineError(
            "the file has one column (no separator found)" if n <= 1 else "no separator splits every line into the same number of fields",
            file=path, hint=_DELIMITER_HINT,
        )
    if len(fits) > 1 and fits[0] != "whitespace":
        # a separator plus spaces (e.g. JOAN's ', ') is that separator; two real separators are ambiguous
        real = [d for d in fits if d != "whitespace"]
        if len(real) > 1:
            raise PipelineError(f"ambiguous separator: {', '.join(repr(d) for d in real)} each split every line alike",
                                file=path, hint=_DELIMITER_HINT)
        return real[0]
    return fits[0]


_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")


def _is_number(cell: str) -> bool:
    return bool(_NUMBER.match(cell.strip().strip('"')))


@dataclass(frozen=True)
class TextLayout:
    """How one text file is written, as found by :func:`detect_text_layout` (nothing left ``auto``)."""

    delimiter: str  # one character or 'whitespace'
    decimal: str  # '.' or ','
    units_row: bool
    names: tuple[str, ...]  # column names: the header's, or TextFormat.column_names
    skip: int  # non-blank lines before the first data row (header, units row)
    encoding: str  # 'utf-8', 'cp1252' or 'latin-1' (text_encoding of the first lines)

    def describe(self) -> str:
        """The layout in words for an error message, e.g. ``';'-separated, decimal ',', a units row, cp1252``."""
        sep = "whitespace-separated" if self.delimiter == "whitespace" else f"{self.delimiter!r}-separated"
        parts = [sep, f"decimal {self.decimal!r}"] + (["a units row"] if self.units_row else []) + [self.encoding]
        return ", ".join(parts)


def detect_text_layout(path: Path, fmt: TextFormat = TextFormat(),
                       head: tuple[list[str], str] | None = None) -> TextLayout:
    """The layout of a text file: what the logs' reader finds, shared with the road's files.

    Each ``auto`` (or None) option of ``fmt`` is detected from the first non-blank lines:
    the delimiter (:func:`detect_delimiter`), a units row (a first row without any number
    under the header, above a row with one), a decimal comma (digits around ``,`` and none
    around ``.``, when ``,`` is not the delimiter), and the encoding (:func:`text_encoding`).

    Parameters
    ----------
    path : Path
        The text file (named in errors).
    fmt : TextFormat
        The options (``ingest``'s text options for a log; the defaults, all detected, for a road file).
    head : tuple of (list of str, str), optional
        The file's first lines and their encoding, when already read.

    Returns
    -------
    TextLayout

    Raises
    ------
    PipelineError
        No header line, or no (or an ambiguous) delimiter.
    """
    lines, encoding = head if head is not None else _first_lines(path)
    if not lines or not lines[0].strip():
        raise PipelineError("no header line (empty file?)", file=path, hint="the first line must name the columns")
    delimiter = fmt.delimiter if fmt.delimiter != "auto" else detect_delimiter(path, lines)
    header_line = None if fmt.column_names else lines[0]
    names = list(fmt.column_names) if fmt.column_names else [h.strip().strip('"') for h in _split(header_line, delimiter)]
    data_lines = lines[0 if fmt.column_names else 1:]
    units_row = fmt.units_row
    if units_row is None:  # a first row without any number under a header
        units_row = (header_line is not None and len(data_lines) >= 2
                     and not any(_is_number(c) for c in _split(data_lines[0], delimiter))
                     and any(_is_number(c) for c in _split(data_lines[1], delimiter)))
    decimal = fmt.decimal
    if decimal == "auto":
        sample = " ".join(data_lines[1 if units_row else 0:])
        decimal = "," if delimiter != "," and re.search(r"\d,\d", sample) and not re.search(r"\d\.\d", sample) else "."
    skip = (0 if fmt.column_names else 1) + (1 if units_row else 0)
    return TextLayout(delimiter, decimal, bool(units_row), tuple(names), skip, encoding)


def read_text_log(path: Path, columns: Iterable[str] | None, fmt: TextFormat = TextFormat(),
                  text_columns: set[str] = frozenset()) -> tuple[Columns, list[str]]:
    """A text log with one header line (or ``fmt.column_names``), optionally a units row.

    Ragged or truncated rows are errors naming the row; a column read twice is an error.
    """
    lines, encoding = _first_lines(path)
    if not lines or not lines[0].strip():
        raise PipelineError("no header line (empty file?)", file=path, hint="the first line must name the columns")
    if fmt.joan:
        from pipeline.ingest.presets import read_joan_log

        return read_joan_log(path, columns, text_columns)
    layout = detect_text_layout(path, fmt, (lines, encoding))
    delimiter, decimal, units_row, names = layout.delimiter, layout.decimal, layout.units_row, list(layout.names)
    wanted = _wanted(columns, names)
    check_duplicated(names, wanted, path)
    source: Any = path
    arrow_delim = delimiter
    if delimiter == "whitespace":  # runs of blanks -> one space, none at line ends (C-speed regex)
        data = Path(path).read_bytes()
        data = re.sub(rb"[ \t]+", b" ", data)
        data = re.sub(rb"(?m)^ | (?=\r?$)", b"", data)
        source, arrow_delim = pa.BufferReader(data), " "
    skip = (0 if fmt.column_names else 1) + (1 if units_row else 0)
    parse = pacsv.ParseOptions(delimiter=arrow_delim)
    read = pacsv.ReadOptions(column_names=_unique(names), skip_rows=skip)
    unique = dict(zip(names, _unique(names)))
    include = [unique[c] for c in wanted]

    def convert(types: dict) -> pacsv.ConvertOptions:
        return pacsv.ConvertOptions(include_columns=include, column_types=types, decimal_point=decimal,
                                    null_values=list(fmt.missing_values), strings_can_be_null=True)

    numeric = {unique[c]: (pa.string() if c in text_columns else pa.float64()) for c in wanted}
    try:
        table = pacsv.read_csv(source, read_options=read, parse_options=parse, convert_options=convert(numeric))
    except pa.ArrowInvalid as err:
        text = str(err)
        if "Expected" in text and "columns" in text:
            row, n_fields = _ragged_row(path, delimiter, len(names), skip)
            raise PipelineError(
                f"row has {n_fields} fields but the header has {len(names)} (truncated or ragged CSV)"
                if row is not None else f"rows of unequal length (truncated or ragged CSV): {text}",
                file=path, row=row, hint="re-export the log; a last line cut short means the export was interrupted; " + _DELIMITER_HINT,
            ) from None
        if "conversion error" not in text:
            raise PipelineError(f"cannot parse the text log: {text}", file=path, hint="check the file is a text log; " + _DELIMITER_HINT) from None
        # a non-numeric cell: re-read as text so that validation can name its row and value
        if isinstance(source, pa.BufferReader):
            source.seek(0)
        table = pacsv.read_csv(source, read_options=read, parse_options=parse,
                               convert_options=convert({c: pa.string() for c in include}))
        if decimal == ",":  # validation parses the text: give it the decimal point
            table = pa.table({c: pa.compute.replace_substring(table.column(c), ",", ".") for c in include})
    return {c: table.column(unique[c]).to_numpy(zero_copy_only=False) if c in text_columns
            else _arrow_to_numpy(table.column(unique[c])) for c in wanted}, names


def _unique(names: list[str]) -> list[str]:
    """Names made unique for the parser (a duplicated column that is not read is harmless)."""
    seen: dict[str, int] = {}
    out = []
    for n in names:
        k = seen.get(n, 0)
        out.append(n if k == 0 else f"{n}\x00{k}")
        seen[n] = k + 1
    return out


def _ragged_row(path: Path, delimiter: str, n_fields: int, skip: int = 1) -> tuple[int | None, int]:
    """First data row (1-based) whose field count differs from the header's (ignores quotes)."""
    data = np.frombuffer(Path(path).read_bytes(), dtype=np.uint8)
    newline = np.flatnonzero(data == ord("\n"))
    ends = np.append(newline, data.size) if data.size and data[-1] != ord("\n") else newline
    starts = np.concatenate([[0], ends[:-1] + 1])
    if delimiter == "whitespace":
        blank_char = (data == ord(" ")) | (data == ord("\t"))
        field_start = ~blank_char & np.concatenate([[True], blank_char[:-1] | (data[:-1] == ord("\n"))])
        field_start &= (data != ord("\n")) & (data != ord("\r"))
        csum = np.concatenate([[0], np.cumsum(field_start)])
        fields = csum[ends] - csum[starts]
    else:
        is_delim = np.concatenate([[0], np.cumsum(data == ord(delimiter))])
        fields = is_delim[ends] - is_delim[starts] + 1
    blank = ends - starts <= (data[np.maximum(ends - 1, 0)] == ord("\r"))
    bad = np.flatnonzero((fields != n_fields) & ~blank)
    bad = bad[bad >= skip]  # the header (and units) lines
    if not bad.size:
        return None, n_fields
    return int(bad[0]) - skip + 1, int(fields[bad[0]])


# -- Parquet -------------------------------------------------------------------------------

def read_parquet_log(path: Path, columns: Iterable[str] | None) -> tuple[Columns, list[str]]:
    try:
        names = pq.read_schema(path).names
        wanted = _wanted(columns, names)
        check_duplicated(names, wanted, path)
        table = pq.read_table(path, columns=wanted)
    except (OSError, pa.ArrowException) as err:
        raise PipelineError(f"cannot read Parquet: {err}", file=path, hint="the file is damaged or not Parquet; re-export it") from None
    return {c: _arrow_to_numpy(table.column(c)) for c in wanted}, names


# -- MATLAB --------------------------------------------------------------------------------

def _as_vector(arr: np.ndarray) -> np.ndarray | None:
    arr = np.asarray(arr)
    if arr.dtype.kind not in "fiub" or arr.ndim == 0:
        return None
    if arr.ndim > 1 and sum(d > 1 for d in arr.shape) > 1:
        return None  # a matrix, not a channel
    return arr.ravel().astype(float, copy=False)


def _mat_columns(found: Columns, origins: dict[str, list[str]], columns: Iterable[str] | None,
                 path: Path) -> tuple[Columns, list[str]]:
    """The requested MATLAB columns; a name that is a variable or field in two places is an error."""
    names = list(found)
    wanted = _wanted(columns, names)
    for c in wanted:
        if len(origins.get(c, [])) > 1:
            raise PipelineError(f"'{c}' occurs twice in the MATLAB file ({' and '.join(origins[c])}); which one is the channel is unknown",
                                file=path, column=c, hint=f"map the channel to one of {origins[c]} in ingest.columns")
    return {c: found[c] for c in wanted}, names


def read_mat5_log(path: Path, columns: Iterable[str] | None) -> tuple[Columns, list[str]]:
    """MATLAB v5/v7 .mat (scipy.io.loadmat)."""
    from scipy.io import loadmat
    from scipy.io.matlab import mat_struct

    try:
        raw = loadmat(path, squeeze_me=True, struct_as_record=False)
    except (ValueError, TypeError, OSError, NotImplementedError) as err:
        raise PipelineError(f"cannot read MATLAB file: {err}", file=path, hint="save it with `save(..., '-v7')` or '-v7.3'") from None
    found: Columns = {}
    origins: dict[str, list[str]] = {}
    for key, value in raw.items():
        if key.startswith("__"):
            continue
        if isinstance(value, mat_struct):
            for field in value._fieldnames:
                vec = _as_vector(getattr(value, field))
                if vec is not None:
                    found.setdefault(field, vec)
                    found[f"{key}.{field}"] = vec
                    origins.setdefault(field, []).append(f"{key}.{field}")
        else:
            vec = _as_vector(value)
            if vec is not None:
                found[key] = vec
                origins.setdefault(key, []).append(key)
    return _mat_columns(found, origins, columns, path)


_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _is_hdf5(path: Path) -> bool:
    """An HDF5 file (a MATLAB v7.3 .mat): its signature at byte 0, 512, 1024, 2048, ... (after a
    user block, 512 bytes in MATLAB's files), as ``h5py.is_hdf5`` finds it, without needing h5py."""
    size = path.stat().st_size
    offset = 0
    with open(path, "rb") as fh:
        while offset + len(_HDF5_SIGNATURE) <= size:
            fh.seek(offset)
            if fh.read(len(_HDF5_SIGNATURE)) == _HDF5_SIGNATURE:
                return True
            offset = 512 if offset == 0 else 2 * offset
    return False


def read_mat73_log(path: Path, columns: Iterable[str] | None) -> tuple[Columns, list[str]]:
    """MATLAB v7.3 .mat (HDF5): datasets stored transposed (column-major)."""
    h5py = need_extra("h5py", "mat", "reading MATLAB v7.3 logs")

    def vector(ds: h5py.Dataset) -> np.ndarray | None:
        cls = ds.attrs.get("MATLAB_class", b"double")
        cls = cls.decode() if isinstance(cls, bytes) else str(cls)
        if cls not in _MATLAB_NUMERIC or ds.attrs.get("MATLAB_empty", 0):
            return None
        return _as_vector(np.asarray(ds[()]).T)

    found: Columns = {}
    origins: dict[str, list[str]] = {}
    try:
        with h5py.File(path, "r") as fh:
            for key, obj in fh.items():
                if key.startswith("#"):
                    continue
                if isinstance(obj, h5py.Dataset):
                    vec = vector(obj)
                    if vec is not None:
                        found[key] = vec
                        origins.setdefault(key, []).append(key)
                elif isinstance(obj, h5py.Group):
                    for field, sub in obj.items():
                        vec = vector(sub) if isinstance(sub, h5py.Dataset) else None
                        if vec is not None:
                            found.setdefault(field, vec)
                            found[f"{key}.{field}"] = vec
                            origins.setdefault(field, []).append(f"{key}.{field}")
    except OSError as err:
        raise PipelineError(f"cannot read MATLAB v7.3 (HDF5) file: {err}", file=path, hint="the file is damaged; re-export it") from None
    return _mat_columns(found, origins, columns, path)
