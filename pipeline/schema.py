"""The canonical log format (METHOD.md section 2): channels, units, sign conventions, run files.

Sign conventions, stated once: ``lateral`` is positive to the LEFT of the road centreline,
``curvature`` is positive in a LEFT curve, ``psi`` is counter-clockwise positive, and
``steer`` and every torque are positive when steering/turning LEFT.

A canonical run is one Parquet file holding the channels as columns and the run's
:class:`RunMeta` as JSON under the schema metadata key ``hsc_run``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.errors import PipelineError
from pipeline.experiment import RESERVED_COLUMNS, level_text
from pipeline.io import atomic_path


@dataclass(frozen=True)
class Channel:
    name: str
    unit: str
    meaning: str


CHANNELS: dict[str, Channel] = {
    c.name: c
    for c in [
        Channel("t", "s", "time since run start, strictly increasing"),
        Channel("station", "m", "distance travelled along the road centreline"),
        Channel("x", "m", "car centre of gravity, world frame"),
        Channel("y", "m", "car centre of gravity, world frame"),
        Channel("psi", "rad", "car heading, world frame, counter-clockwise positive"),
        Channel("lateral", "m", "signed lateral offset of the COG from the centreline, positive left"),
        Channel("curvature", "1/m", "road curvature at the car's station, positive for a left curve"),
        Channel("steer", "rad", "steering-wheel angle, positive = steering left"),
        Channel("torque_driver", "Nm", "torque the driver applies to the wheel, positive = left"),
        Channel("torque_hsc", "Nm", "total controller torque (feedforward + feedback + authority)"),
        Channel("torque_ff", "Nm", "feedforward (LoHS) part of the controller torque"),
        Channel("torque_fb", "Nm", "feedback (SoHF) part of the controller torque"),
    ]
}

#: Channels every manual (day-1) run must provide (station, lateral, curvature may be derived).
MANUAL_REQUIRED = ("t", "station", "lateral", "curvature", "steer", "torque_driver")
#: Extra channels of a haptic (day-2) run.
HAPTIC_REQUIRED = ("torque_hsc", "torque_ff", "torque_fb")
#: Channels derivable from x, y and the road when a log lacks them.
DERIVABLE = ("station", "lateral", "curvature")
#: Channels kept in float64 whatever the storage precision (their magnitude needs it).
FLOAT64_CHANNELS = ("t", "station", "x", "y")

META_KEY = b"hsc_run"


@dataclass(frozen=True)
class RunMeta:
    """What a run is: who drove, which day and condition, which trial.

    ``condition`` maps each within factor of ``design.within`` to the run's level, in the
    design's factor order (``{"hcr": "R4L4", "ff": 0.92}`` in the demo); a manual-session run
    has every factor at None (``{"hcr": None, "ff": None}``), so that every run of a project
    carries the same factor columns into the tables.
    """

    participant: str
    day: int
    trial: int
    condition: dict[str, Any] = field(default_factory=dict)
    training: bool = False
    synthetic: bool = False
    group: str | None = None
    source_file: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def haptic(self) -> bool:
        return any(v is not None for v in self.condition.values())

    def level(self, factor: str) -> Any:
        """The run's level of ``factor`` (None on a manual run or for an undeclared factor)."""
        return self.condition.get(factor)

    @property
    def condition_text(self) -> str:
        """``'manual'`` or the levels joined by ``-`` in factor order (``'R4L4-0.92'``)."""
        return "-".join(level_text(v) for v in self.condition.values()) if self.haptic else "manual"

    @property
    def run_id(self) -> str:
        """A file-name-safe identifier, unique per (participant, day, condition, trial)."""
        tr = "train" if self.training else "t"
        return f"p{self.participant}_d{self.day}_{self.condition_text}_{tr}{self.trial}"

    def to_json(self) -> str:
        data = dataclasses.asdict(self)
        data["condition"] = [[k, v] for k, v in self.condition.items()]  # a list: sort_keys must not reorder the factors
        return json.dumps(data, sort_keys=True)

    @classmethod
    def from_json(cls, text: str | bytes) -> RunMeta:
        data = json.loads(text)
        if isinstance(data.get("condition"), list):
            data["condition"] = {k: v for k, v in data["condition"]}
        elif "condition" not in data and data.get("hcr") is not None:  # written before factors had names
            data["condition"] = {"hcr": data["hcr"], "ff": data.get("ff")}
        known = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})

    @classmethod
    def from_record(cls, rec: dict[str, Any], factors: tuple[str, ...] | list[str] = (), **overrides: Any) -> RunMeta:
        """From a manifest row (``participant, day, <factors>, trial, training``...).

        ``factors``: the design's within factors, in order; a row's blank factors are None.
        """

        def blank(v: Any) -> bool:
            return v is None or (isinstance(v, float) and math.isnan(v)) or (isinstance(v, str) and not v.strip())

        condition = {f: None if blank(rec.get(f)) else rec[f] for f in factors}
        training = rec.get("training", False)
        if isinstance(training, str):
            training = training.strip().lower() in ("1", "true", "yes", "y")
        values = dict(
            participant=str(rec["participant"]),
            day=int(rec["day"]),
            trial=int(rec["trial"]),
            condition=condition,
            training=bool(training),
            synthetic=bool(rec.get("synthetic", False)) and str(rec.get("synthetic")).lower() not in ("false", "0"),
            group=None if blank(rec.get("group")) else str(rec["group"]),
        )
        values.update(overrides)
        return cls(**values)


def run_row(meta: RunMeta) -> dict[str, Any]:
    """A run's metadata as the leading columns of a per-run table, one value each.

    ``run_id, participant, day``, the run's level of each within factor (columns named by the
    design's factors, None on a manual run), ``trial, training, group, synthetic``.
    """
    return {"run_id": meta.run_id, "participant": meta.participant, "day": meta.day, **meta.condition,
            "trial": meta.trial, "training": meta.training, "group": meta.group, "synthetic": meta.synthetic}


def run_row_columns(factors: list[str] | tuple[str, ...]) -> list[str]:
    """The column names of :func:`run_row` for a design with within ``factors``."""
    return ["run_id", "participant", "day", *factors, "trial", "training", "group", "synthetic"]


def table_factors(table: pd.DataFrame) -> list[str]:
    """The within-factor columns of a per-run table laid out as :func:`run_row` lays them out:
    the columns between ``day`` and ``trial`` (``participant`` before them). A table of another
    layout, or one with a known non-factor column there, is an error: give its factors."""
    columns = list(table.columns)
    ok = all(c in columns for c in ("participant", "day", "trial")) and (
        columns.index("participant") < columns.index("day") < columns.index("trial"))
    between = columns[columns.index("day") + 1:columns.index("trial")] if ok else []
    if not ok or any(c in RESERVED_COLUMNS for c in between):
        raise PipelineError(f"not a per-run table (columns {columns[:8]}...): its within factors are not known",
                            hint="give the design's factors (design.within) explicitly")
    return between


def numeric_levels(frame: pd.DataFrame, factors) -> pd.DataFrame:
    """``frame`` with each factor column whose values are all numbers (or missing) made float.

    A numeric factor (a gain 0.5 / 0.92) is numeric in the tables, a named one (R4L4) text,
    whichever way the run metadata carried it.
    """
    for factor in factors:
        if factor in frame:
            values = frame[factor].dropna()
            if len(values) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                frame[factor] = pd.to_numeric(frame[factor])
    return frame


def median_time_step_s(t_s: Any) -> float:
    """A run's time step [s]: the median of its successive differences of ``t``, the convention
    of ingest's rate check, the segmentation and the metrics (robust to a few dropped samples)."""
    import numpy as np

    return float(np.median(np.diff(np.asarray(t_s, dtype=float))))


def write_run(df: pd.DataFrame, meta: RunMeta, path: str | Path, float32: bool = True) -> Path:
    """Write a canonical run atomically; channels in float32 unless in FLOAT64_CHANNELS.

    The Arrow arrays are built straight from the numpy columns (no pandas conversion) and the
    float channels are written without dictionary encoding: measured floats rarely repeat, so
    pyarrow's default dictionary pass only costs time (6.6x the write of this table).
    """
    import numpy as np

    unknown = [c for c in df.columns if c not in CHANNELS]
    if unknown:
        raise PipelineError(f"not canonical channels: {unknown}", file=path, hint=f"canonical channels are {list(CHANNELS)}")
    names = [str(c) for c in df.columns]
    arrays = [pa.array(np.ascontiguousarray(df[c].to_numpy(),
                                            dtype=np.float32 if float32 and c not in FLOAT64_CHANNELS else np.float64))
              for c in names]
    table = pa.Table.from_arrays(arrays, names=names).replace_schema_metadata({META_KEY: meta.to_json().encode()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, use_dictionary=False)
    return Path(path)


def read_run(path: str | Path, columns: list[str] | None = None) -> tuple[pd.DataFrame, RunMeta]:
    """Read a canonical run: its channels as float64 columns and its metadata."""
    channels, meta = read_run_arrays(path, columns)
    return pd.DataFrame(channels, copy=False), meta


def read_run_arrays(path: str | Path, columns: list[str] | None = None,
                    optional: tuple[str, ...] = ()) -> tuple[dict[str, Any], RunMeta]:
    """:func:`read_run` as a dict of float64 arrays (the per-run stages: no DataFrame per run).

    A channel of ``columns`` the run lacks is an error naming the file and the channel, unless
    it is in ``optional`` (then it is left out: the controller torques of a manual run).
    """
    import numpy as np

    table, meta = _read_run_table(path, columns, optional)
    # the columns go to float64 numpy arrays straight, without pandas' Arrow conversion and a
    # second float64 copy
    channels = {name: np.asarray(table.column(i).to_numpy(), dtype=np.float64) for i, name in enumerate(table.column_names)}
    return channels, meta


def read_runs_end_to_end(paths: list[str | Path], columns: list[str],
                         optional: tuple[str, ...] = ()) -> tuple[dict[str, Any], list[int], list[dict[str, Any]], list[RunMeta]]:
    """Several runs' ``columns`` laid end to end in one float64 array each, as read (the metrics
    of a batch of runs: no second copy to lay them so).

    Returns ``(channels, lengths, runs, metas)``: ``channels[name]`` holds every run's samples in
    turn (NaN where a run lacks an ``optional`` channel), ``lengths`` each run's number of
    samples, ``runs[k]`` run k's channels as views of them (the channels it has), as
    :func:`read_run_arrays` gives them.
    """
    import numpy as np

    read = [_read_run_table(path, columns, optional) for path in paths]
    lengths = [table.num_rows for table, _ in read]
    starts = np.cumsum([0, *lengths])
    channels = {name: np.empty(int(starts[-1])) for name in columns}
    runs = []
    for k, (table, _) in enumerate(read):
        lo, hi = int(starts[k]), int(starts[k + 1])
        for name in columns:
            if name in table.column_names:
                np.copyto(channels[name][lo:hi], table.column(name).to_numpy())
            else:
                channels[name][lo:hi] = np.nan
        runs.append({name: channels[name][lo:hi] for name in table.column_names})
    return channels, lengths, runs, [meta for _, meta in read]


def _read_run_table(path: str | Path, columns: list[str] | None, optional: tuple[str, ...]) -> tuple[pa.Table, RunMeta]:
    path = Path(path)
    try:
        # one file, not a dataset: pq.read_table with columns goes through the dataset scanner,
        # ~1 ms more per run; ParquetFile.read leaves out a column the file lacks. A local file
        # gains nothing from pre-buffering (coalesced reads are for object stores), and a pool
        # worker (one Arrow thread) nothing from handing its columns to Arrow's thread pool:
        # ~0.2 ms of a 1.1 ms read in a worker
        with pq.ParquetFile(path, pre_buffer=False) as file:
            table = file.read(columns=columns, use_threads=pa.cpu_count() > 1)
    except (OSError, pa.ArrowInvalid) as err:
        raise PipelineError(f"cannot read canonical run: {err}", file=path,
                            hint="run `hsc run` (or `hsc ingest`): the run is made anew") from None
    missing = [c for c in columns or () if c not in table.column_names and c not in optional]
    if missing:
        raise PipelineError(f"run lacks channel(s) {missing}", file=path, column=missing[0],
                            hint="map them in params.yaml ingest.columns (docs/ingest.md) and re-run `hsc ingest`")
    # the metadata is in the table's schema already (no second open of the file for it, even
    # when only some columns were read)
    meta_raw = (table.schema.metadata or {}).get(META_KEY)
    if meta_raw is None:
        raise PipelineError("no run metadata (not written by hsc ingest)", file=path, hint="re-run `hsc ingest`")
    return table, RunMeta.from_json(meta_raw)


#: read_run_meta's answers in this process, by (path, size, modification time, inode): the
#: per-run stages of one ``hsc run`` each key every run by its metadata (thousands of reads)
_META_SEEN: dict[tuple, RunMeta] = {}


def read_run_meta(path: str | Path) -> RunMeta:
    """Only the metadata of a canonical run (cheap: reads the footer; a file unchanged since
    this process last read it is not read again -- runs are replaced, never edited in place)."""
    try:
        st = os.stat(path)
        seen = (os.path.abspath(path), st.st_size, st.st_mtime_ns, st.st_ino)
    except OSError:
        seen = None
    if seen is not None and seen in _META_SEEN:
        return _META_SEEN[seen]
    meta = _read_run_meta(path)
    if seen is not None:
        if len(_META_SEEN) > 100_000:
            _META_SEEN.clear()
        _META_SEEN[seen] = meta
    return meta


def _read_run_meta(path: str | Path) -> RunMeta:
    try:
        meta_raw = (pq.read_schema(path).metadata or {}).get(META_KEY)
    except (OSError, pa.ArrowInvalid) as err:  # a truncated or foreign file: one line, not a traceback
        raise PipelineError(f"cannot read canonical run: {err}", file=path,
                            hint="run `hsc run` (or `hsc ingest`): the run is made anew") from None
    if meta_raw is None:
        raise PipelineError("no run metadata (not written by hsc ingest)", file=path, hint="re-run `hsc ingest`")
    return RunMeta.from_json(meta_raw)


def list_runs(runs_dir: str | Path) -> list[Path]:
    """The canonical runs of a folder: those of its ``index.csv`` (the last ``hsc ingest``),
    or every ``*.parquet`` when there is no index. A leftover file of a run since removed from
    the manifest is thus not analysed."""
    import pandas as pd

    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        raise PipelineError("folder of canonical runs not found", file=runs_dir, hint="run `hsc ingest` first or pass --runs")
    index = runs_dir / "index.csv"
    if index.exists():
        files = [runs_dir / name for name in pd.read_csv(index, dtype={"file": str})["file"]]
    else:
        files = sorted(runs_dir.glob("*.parquet"))
    if not files:
        raise PipelineError("no canonical runs (*.parquet) in the folder", file=runs_dir, hint="run `hsc ingest` first or pass --runs")
    return files
