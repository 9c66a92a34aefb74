"""Ingest: raw simulator logs -> validated canonical runs (METHOD.md section 2).

:func:`ingest_run` turns one raw log into a canonical DataFrame (pure apart from reading the
file, which is opened read-only). :func:`ingest_manifest` does every run of a manifest in
parallel, writes one Parquet per run (``<out_dir>/<run_id>.parquet``) and ``index.csv``, and
returns a summary in which each failed run says what is wrong and what to do. A failed run
writes nothing; the other runs are still ingested.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.ingest.derive import derive_road_channels
from pipeline.ingest.manifest import ManifestRun, read_manifest
from pipeline.ingest.readers import read_log
from pipeline.ingest.units import canonical_unit, factor_to_si
from pipeline.ingest.validate import (
    as_numeric,
    check_angle_units,
    check_lengths,
    check_required,
    check_sample_rate,
    check_time,
    fill_short_gaps,
)
from pipeline.road.geometry import Road
from pipeline.schema import CHANNELS, RunMeta, write_run

INDEX_COLUMNS = ["run_id", "file", "participant", "day", "hcr", "ff", "trial", "training", "group", "synthetic",
                 "n_samples", "source_file"]


def channel_sources(cfg: Any) -> dict[str, tuple[str, str, float]]:
    """Canonical channel -> (raw column, declared unit, factor to SI), from ``ingest.columns``.

    Channels not in the mapping are read under their own name in their canonical unit. A key
    that is not a canonical channel, an unknown unit, or a unit of the wrong dimension is an
    error (about params.yaml, so it stops the whole ingest).
    """
    unknown = [k for k in cfg.columns if k not in CHANNELS]
    if unknown:
        raise PipelineError(f"ingest.columns: {unknown} not canonical channel(s)", column=unknown[0],
                            hint=f"canonical channels are {', '.join(CHANNELS)}")
    out = {}
    for ch, spec in CHANNELS.items():
        col, unit = (cfg.columns[ch].column, cfg.columns[ch].unit) if ch in cfg.columns else (ch, spec.unit)
        out[ch] = (col, canonical_unit(unit), factor_to_si(ch, unit, file="params.yaml (ingest.columns)", column=col))
    return out


def ingest_run(raw_path: str | Path, meta: RunMeta, cfg: Any, road: Road) -> pd.DataFrame:
    """One raw log as a canonical run: SI units, validated, short gaps filled, road channels derived.

    Parameters
    ----------
    raw_path : the log (CSV, Parquet, .mat v5 or v7.3); opened read-only.
    meta : the run's metadata (a haptic run, ``meta.hcr`` set, needs the torque channels).
    cfg : the ``ingest`` section of params.
    road : the road, to derive station / lateral / curvature when the log lacks them.

    Returns
    -------
    DataFrame of the canonical channels present (in schema order), ``t`` starting at 0.
    ``df.attrs["derived"]`` lists the channels computed from the road.
    """
    file = str(raw_path)
    sources = channel_sources(cfg)
    raw, available = read_log(raw_path, [col for col, _, _ in sources.values()], cfg.csv_delimiter)
    present = [ch for ch, (col, _, _) in sources.items() if col in raw]
    derive = check_required(present, meta.haptic, {ch: s[0] for ch, s in sources.items()}, available, file)
    values = {ch: as_numeric(raw[sources[ch][0]], ch, file) for ch in present}
    check_lengths(values, file)

    t = values.pop("t") * sources["t"][2]
    check_time(t, file)
    t = t - t[0]  # canonical t is time since run start
    rate_hz = check_sample_rate(t, cfg.sample_rate_hz, cfg.sample_rate_tolerance, file)
    channels = {"t": t}
    for ch, v in values.items():
        v = v * sources[ch][2] if sources[ch][2] != 1.0 else v
        channels[ch] = fill_short_gaps(v, t, cfg.max_gap_s, 1.0 / rate_hz, ch, file)
    check_angle_units(channels.get("steer"), channels.get("psi"), t, cfg.max_steer_rad, cfg.max_yaw_rate_rad_s,
                      file, declared={ch: sources[ch][1] for ch in ("steer", "psi")})
    channels.update(derive_road_channels(channels, road, derive))
    df = pd.DataFrame({ch: channels[ch] for ch in CHANNELS if ch in channels})
    df.attrs["derived"] = derive
    return df


# -- orchestration -------------------------------------------------------------------------

@dataclass
class Failure:
    """A run that was not ingested: where, what is wrong, what to do."""

    file: str
    what: str
    hint: str | None = None


@dataclass
class IngestSummary:
    n_runs: int
    out_dir: Path
    index: Path
    ingested: list[str] = field(default_factory=list)  # run ids (including cached)
    cached: list[str] = field(default_factory=list)  # run ids found up to date
    failures: list[Failure] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures

    def text(self) -> str:
        lines = [f"hsc ingest: {self.n_runs} run(s): {len(self.ingested) - len(self.cached)} ingested, "
                 f"{len(self.cached)} up to date -> {self.out_dir}"
                 + (f", {len(self.failures)} FAILED" if self.failures else "")]
        if self.failures:
            lines.append("failed runs (nothing was written for them):")
            for f in self.failures:
                lines.append(f"  {f.file}: {f.what}" + (f"\n      what to do: {f.hint}" if f.hint else ""))
        return "\n".join(lines)


def _where_what(err: PipelineError) -> str:
    return str(PipelineError(err.message, file=err.file, row=err.row, column=err.column))


#: Bump when ingest's output for the same input changes, so cached runs are redone.
INGEST_VERSION = 1


def run_key(raw_digest: str, meta: RunMeta, cfg: Any, road_cfg: Any) -> str:
    """Content key of one run's ingest: the raw file's digest, its metadata, the parameters."""
    from pipeline.cache import content_key

    return content_key(raw_digest, meta.to_json(), cfg.model_dump(mode="json", exclude={"workers"}),
                       road_cfg.model_dump(mode="json"), INGEST_VERSION)


#: Record of the raw files' digests (pipeline.cache.file_digests): only files whose size or
#: modification time changed are re-hashed; hashing ~1 GB of logs on every ingest would
#: otherwise dominate re-running the pipeline after adding one participant.
RAW_DIGESTS = "raw_digests.json"


def _cached_samples(out_path: Path, key: str) -> int | None:
    """Number of samples of an up-to-date output of this key, None if it must be (re)made."""
    import pyarrow.parquet as pq

    from pipeline.schema import read_run_meta

    if not out_path.exists():
        return None
    try:
        if read_run_meta(out_path).extra.get("ingest_key") != key:
            return None
        return pq.ParquetFile(out_path).metadata.num_rows
    except Exception:  # unreadable leftovers are simply redone
        return None


@functools.lru_cache(maxsize=4)
def _road(road_cfg_json: str) -> Road:
    from pipeline.road.config import Config as RoadConfig
    from pipeline.road.geometry import road_from_config

    return road_from_config(RoadConfig.model_validate_json(road_cfg_json))


def _ingest_task(task: tuple) -> tuple[str, Any, Any]:
    """Ingest and write one run (in a worker); errors come back as text, never raised."""
    raw_path, raw_digest, meta, out_path, cfg, road_cfg = task
    try:
        key = run_key(raw_digest, meta, cfg, road_cfg)
        cached = _cached_samples(out_path, key)
        if cached is not None:
            return "cached", cached, None
        df = ingest_run(raw_path, meta, cfg, _road(road_cfg.model_dump_json()))
        extra = {**meta.extra, "ingest_key": key}
        derived = df.attrs.get("derived", [])
        if derived:
            extra["derived_channels"] = list(derived)
        write_run(df, dataclasses.replace(meta, extra=extra), out_path, float32=cfg.float32)
        return "ok", len(df), None
    except PipelineError as err:
        return "error", _where_what(err), err.hint
    except Exception as err:  # a bug or an unforeseen file problem must not stop the other runs
        return "error", f"{raw_path}: unexpected {type(err).__name__}: {err}", "please report this together with the file"


def find_manifests(folder: str | Path) -> list[Path]:
    """The runs.csv of every participant folder added under ``folder`` (``<folder>/<id>/runs.csv``)."""
    folder = Path(folder)
    return sorted(folder.glob("*/runs.csv")) if folder.is_dir() else []


def ingest_manifest(
    runs_csv: str | Path | list[str | Path],
    participants_csv: str | Path | None,
    out_dir: str | Path,
    cfg: Any,
    road_cfg: Any,
    progress: bool = True,
    design: Any = None,
) -> IngestSummary:
    """Validate and convert every run of ``runs_csv``; write ``out_dir/<run_id>.parquet`` and ``index.csv``.

    ``runs_csv`` may be a list of manifests (e.g. the main one plus one per added
    participant), each with its participants.csv beside it; a run id occurring in two of them
    is an error for both. Runs are processed in parallel (:func:`pipeline.parallel.map_runs`:
    ``cfg.workers`` processes, or a Dask cluster). A run whose output already holds the same
    content key (raw bytes, metadata, parameters) is not redone. A run that fails writes
    nothing and is listed in the summary's ``failures``; the index lists the runs of this
    call's manifests that are ingested.
    """
    from pipeline.cache import file_digests
    from pipeline.io import write_csv
    from pipeline.parallel import map_runs

    out_dir = Path(out_dir)
    channel_sources(cfg)  # a mapping error concerns every run: stop before starting
    manifests = list(runs_csv) if isinstance(runs_csv, (list, tuple)) else [runs_csv]
    runs: list[ManifestRun] = []
    for k, manifest in enumerate(manifests):
        runs += read_manifest(manifest, participants_csv if k == 0 else None, design=design)
    seen: dict[str, ManifestRun] = {}
    for run in runs:
        if run.error is None and run.meta is not None:
            other = seen.get(run.meta.run_id)
            if other is not None:
                for r in (run, other):
                    r.error = PipelineError(f"run {run.meta.run_id} is listed in two manifests ({other.file_text}, {run.file_text})",
                                            file=r.file_text, hint="remove one of the two rows")
            else:
                seen[run.meta.run_id] = run
    summary = IngestSummary(n_runs=len(runs), out_dir=out_dir, index=out_dir / "index.csv")
    todo: list[ManifestRun] = []
    for run in runs:
        if run.error is not None:
            summary.failures.append(Failure(run.file_text or f"row {run.row}", _where_what(run.error), run.error.hint))
        else:
            todo.append(run)

    digests = file_digests([run.path for run in todo], out_dir / RAW_DIGESTS)
    tasks = [(run.path, digest, run.meta, out_dir / f"{run.meta.run_id}.parquet", cfg, road_cfg)
             for run, digest in zip(todo, digests)]
    results = map_runs(_ingest_task, tasks, workers=cfg.workers, desc="ingest", progress=progress)

    index_rows = []
    for run, (status, value, hint) in zip(todo, results):
        if status in ("ok", "cached"):
            m = run.meta
            summary.ingested.append(m.run_id)
            if status == "cached":
                summary.cached.append(m.run_id)
            index_rows.append(dict(run_id=m.run_id, file=f"{m.run_id}.parquet", participant=m.participant, day=m.day,
                                   hcr=m.hcr, ff=m.ff, trial=m.trial, training=m.training, group=m.group,
                                   synthetic=m.synthetic, n_samples=value, source_file=m.source_file))
        else:
            summary.failures.append(Failure(run.file_text, value, hint))
    index = pd.DataFrame(index_rows, columns=INDEX_COLUMNS)
    index["n_samples"] = index["n_samples"].astype(np.int64)
    write_csv(index, summary.index)
    return summary
