"""Ingest: raw simulator logs -> validated canonical runs (METHOD.md section 2).

:func:`ingest_run` turns one raw log into a canonical DataFrame (pure apart from reading the
file, which is opened read-only). :func:`ingest_manifest` does every run of a manifest in
parallel, writes one Parquet per run (``<out_dir>/<run_id>.parquet``) and ``index.csv``, and
returns a summary in which each failed run says what is wrong and what to do. A failed run
writes nothing; the other runs are still ingested.
"""

from __future__ import annotations

import dataclasses
import json
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.ingest.derive import derive_road_channels
from pipeline.ingest.manifest import ManifestRun, mark_shared_files, read_manifest
from pipeline.ingest.readers import read_log
from pipeline.ingest.units import canonical_unit, factor_to_si
from pipeline.ingest.validate import (
    as_numeric,
    check_angle_units,
    check_curves_covered,
    check_finite,
    check_lateral,
    check_lengths,
    check_required,
    check_sample_rate,
    check_time,
    fill_short_gaps,
)
from pipeline.road.geometry import Road
from pipeline.schema import CHANNELS, RunMeta, write_run

def index_columns(factors) -> list[str]:
    """Columns of the ingest's index.csv: the run's identity, its level of each within factor, its size and source."""
    return ["run_id", "file", "participant", "day", *factors, "trial", "training", "group", "synthetic",
            "n_samples", "source_file"]


@dataclass(frozen=True)
class Source:
    """Where one canonical channel comes from: candidate columns (the first present wins; a
    column may be a glob pattern) with their unit and time format, and the factor to SI
    including ``scale`` and ``sign`` (applied unit, then scale, then sign)."""

    channel: str
    candidates: tuple[tuple[str, str, float, str], ...]  # (column, unit, factor incl. scale and sign, time format)

    @property
    def column(self) -> str:
        return self.candidates[0][0]

    @property
    def unit(self) -> str:
        return self.candidates[0][1]

    @property
    def factor(self) -> float:
        return self.candidates[0][2]


def channel_sources(cfg: Any) -> dict[str, Source]:
    """Canonical channel -> :class:`Source`, from ``ingest.preset`` and ``ingest.columns``.

    Channels in neither are read under their own name in their canonical unit. A key that is
    not a canonical channel, an unknown unit, or a unit of the wrong dimension is an error
    (about params.yaml, so it stops the whole ingest).
    """
    from pipeline.ingest.presets import JOAN_COLUMNS

    unknown = [k for k in cfg.columns if k not in CHANNELS]
    if unknown:
        raise PipelineError(f"ingest.columns: {unknown} not canonical channel(s)", column=unknown[0],
                            hint=f"canonical channels are {', '.join(CHANNELS)}")
    preset = JOAN_COLUMNS if getattr(cfg, "preset", None) == "joan" else {}
    where = "params.yaml (ingest.columns)"
    out = {}
    for ch, spec in CHANNELS.items():
        mapping = cfg.columns.get(ch)
        base = preset.get(ch, [(ch, spec.unit, 1, cfg.time_format)])
        if mapping is not None and (mapping.column is not None or mapping.unit is not None):
            base = [(mapping.column or base[0][0], mapping.unit or base[0][1], 1 if mapping.column else base[0][2],
                     cfg.time_format if mapping.column or len(base) == 1 else base[0][3])]
        scale, sign = (mapping.scale, mapping.sign) if mapping is not None else (1.0, 1)
        cands = []
        for col, unit, preset_sign, time_format in base:
            factor = factor_to_si(ch, unit, file=where, column=col)
            if ch == "t" and time_format != "number":
                factor = 1.0  # clock / date-time stamps are converted to seconds
            cands.append((col, canonical_unit(unit), factor * scale * sign * preset_sign, time_format))
        out[ch] = Source(ch, tuple(cands))
    return out


def _resolve(sources: dict[str, Source], available: list[str], file: str) -> dict[str, tuple[str, float, str, str]]:
    """Channel -> (column, factor, time format, unit) of the candidates present in the log."""
    import fnmatch

    have = set(available)
    out = {}
    for ch, src in sources.items():
        for col, unit, factor, time_format in src.candidates:
            matches = [col] if col in have else fnmatch.filter(available, col) if any(c in col for c in "*?[") else []
            if len(matches) > 1:
                raise PipelineError(f"column pattern '{col}' of channel '{ch}' matches {len(matches)} columns: {matches[:4]}",
                                    file=file, column=ch, hint=f"name the one to use: ingest.columns: {{{ch}: {{column: ...}}}}")
            if matches:
                out[ch] = (matches[0], factor, time_format, unit)
                break
    return out


def ingest_run(raw_path: str | Path, meta: RunMeta, cfg: Any, road: Road) -> pd.DataFrame:
    """One raw log as a canonical run: SI units, validated, short gaps filled, road channels derived.

    Parameters
    ----------
    raw_path : the log (text, Parquet, .mat v5 or v7.3); opened read-only.
    meta : the run's metadata (a haptic run, ``meta.condition`` set, needs the torque channels).
    cfg : the ``ingest`` section of params.
    road : the road (in the pipeline's frame), to derive station / lateral / curvature when
        the log lacks them and to check that the log covers every curve.

    Returns
    -------
    DataFrame of the canonical channels present (in schema order), ``t`` starting at 0.
    ``df.attrs["derived"]`` lists the channels computed (from the road, or psi from the course).
    """
    from pipeline.ingest.presets import clock_to_seconds, datetime_to_seconds
    from pipeline.ingest.readers import TextFormat
    from pipeline.road.frame import is_identity, to_pipeline_frame

    file = str(raw_path)
    sources = channel_sources(cfg)
    patterns = [c[0] for src in sources.values() for c in src.candidates]
    time_text = [c[0] for c in sources["t"].candidates if c[3] == "datetime"]
    raw, available = read_log(raw_path, patterns, TextFormat.from_config(cfg), text_columns=time_text)
    resolved = _resolve(sources, list(raw), file)
    present = list(resolved)
    derive = check_required(present, meta.haptic, {ch: s.column for ch, s in sources.items()}, available, file)
    t_col, t_factor, t_format, _ = resolved["t"]
    raw_t = raw[t_col]
    if t_format == "datetime":
        t = datetime_to_seconds(raw_t)
    else:
        t = as_numeric(raw_t, "t", file)
        t = clock_to_seconds(t) if t_format == "clock" else t * t_factor
    values = {ch: as_numeric(raw[resolved[ch][0]], ch, file) for ch in present if ch != "t"}
    check_lengths({"t": t, **values}, file)
    check_finite({"t": t, **values}, file)

    check_time(t, file)
    t = t - t[0]  # canonical t is time since run start
    rate_hz = check_sample_rate(t, cfg.sample_rate_hz, cfg.sample_rate_tolerance, file)
    channels = {"t": t}
    for ch, v in values.items():
        factor = resolved[ch][1]
        v = v * factor if factor != 1.0 else v
        channels[ch] = fill_short_gaps(v, t, cfg.max_gap_s, 1.0 / rate_hz, ch, file)
    check_angle_units(channels.get("steer"), channels.get("psi"), t, cfg.max_steer_rad, cfg.max_yaw_rate_rad_s,
                      file, declared={ch: resolved[ch][3] for ch in ("steer", "psi") if ch in resolved})
    frame = _effective_frame(cfg)
    if "x" in channels and "y" in channels and not is_identity(frame):
        channels["x"], channels["y"], psi = to_pipeline_frame(channels["x"], channels["y"], channels.get("psi"),
                                                              tuple(frame.origin_m), frame.rotation_deg, frame.mirror_y)
        if psi is not None:
            channels["psi"] = psi
    channels.update(derive_road_channels(channels, road, derive))
    if "psi" not in channels and "x" in channels and "y" in channels:
        channels["psi"] = course_angle(channels["t"], channels["x"], channels["y"])
        derive = [*derive, "psi"]
    check_lateral(channels["lateral"], cfg.max_abs_lateral_m, file, derived="lateral" in derive)
    check_curves_covered(channels["station"], road, file)
    df = pd.DataFrame({ch: channels[ch] for ch in CHANNELS if ch in channels})
    df.attrs["derived"] = derive
    return df


def _effective_frame(cfg: Any) -> Any:
    """``ingest.frame``, or the preset's frame when the frame is not set in params."""
    from pipeline.ingest.config import FrameConfig
    from pipeline.ingest.presets import JOAN_FRAME

    if getattr(cfg, "preset", None) == "joan" and "frame" not in cfg.model_fields_set:
        return FrameConfig(**JOAN_FRAME)
    return cfg.frame


def course_angle(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The car's course angle [rad]: direction of travel atan2(dy/dt, dx/dt), unwrapped.

    This is the direction of the velocity, not the yaw (heading) of the car body: the two
    differ by the side-slip angle (a few tenths of a degree in lane keeping at 80 km/h).
    Derivatives by :func:`numpy.gradient` (central differences, one-sided at the ends).
    """
    return np.unwrap(np.arctan2(np.gradient(y, t), np.gradient(x, t)))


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
INGEST_VERSION = 2


def road_files_digest(road_cfg: Any) -> str | None:
    """Digest of the road files a run's station and lateral come from (None without one): an
    edited centreline re-ingests every run even with params unchanged."""
    from pipeline.cache import file_digest

    files = [f for f in (road_cfg.centreline_file, road_cfg.road_file) if f]
    return "|".join(file_digest(Path(f)) for f in files) if files else None


def run_key(raw_digest: str, meta: RunMeta, cfg: Any, road_cfg: Any, road_digest: str | None = None) -> str:
    """Content key of one run's ingest: the raw file's digest, its metadata, the parameters."""
    from pipeline.cache import content_key

    parts = (raw_digest, meta.to_json(), cfg.model_dump(mode="json", exclude={"workers"}), road_cfg.model_dump(mode="json"),
             INGEST_VERSION)
    return content_key(*parts, road_digest) if road_digest is not None else content_key(*parts)


#: Record of the raw files' digests (pipeline.cache.file_digests), in the ingest cache folder:
#: only files whose size or modification time changed are re-hashed; hashing ~1 GB of logs on
#: every ingest would otherwise dominate re-running the pipeline after adding one participant.
RAW_DIGESTS = "raw_digests.json"


# The ingest cache (pipeline.cache.stage_cache("ingest")) keeps every canonical run as
# ``<key>.parquet`` with ``<key>.json`` beside it, written last: the file's size, modification
# time and number of samples. An entry is used only when the file is exactly as written (same
# size and modification time), so a truncated or edited file -- also through the hard link that
# puts it into the runs folder -- is made anew. The stage outputs are links to these files.
def _cache_entry(cache: Path, key: str) -> tuple[Path, Path]:
    return cache / f"{key}.parquet", cache / f"{key}.json"


def _cached_samples(cache: Path, key: str) -> int | None:
    """Number of samples of the cache entry of ``key``, None if it is absent or not as written."""
    data, note = _cache_entry(cache, key)
    try:
        written = json.loads(note.read_text())
        st = data.stat()
    except (OSError, ValueError):
        return None
    if not isinstance(written, dict) or [written.get("size"), written.get("mtime_ns")] != [st.st_size, st.st_mtime_ns]:
        return None
    return int(written["n_samples"])


@functools.lru_cache(maxsize=4)
def _road(road_cfg_json: str, frame_json: str) -> Road:
    from pipeline.ingest.config import FrameConfig
    from pipeline.road.config import Config as RoadConfig
    from pipeline.road.geometry import road_from_config

    return road_from_config(RoadConfig.model_validate_json(road_cfg_json), FrameConfig.model_validate_json(frame_json))


def _ingest_task(task: tuple) -> tuple[str, Any, Any]:
    """Ingest one run into the cache and link it into the runs folder (in a worker); errors
    come back as text, never raised."""
    from pipeline.cache import link_into_place
    from pipeline.io import write_json

    raw_path, key, meta, out_path, cache, cfg, road_cfg = task
    try:
        df = ingest_run(raw_path, meta, cfg, _road(road_cfg.model_dump_json(), _effective_frame(cfg).model_dump_json()))
        extra = {**meta.extra, "ingest_key": key}
        derived = df.attrs.get("derived", [])
        if derived:
            extra["derived_channels"] = list(derived)
        data, note = _cache_entry(cache, key)
        note.unlink(missing_ok=True)
        write_run(df, dataclasses.replace(meta, extra=extra), data, float32=cfg.float32)
        st = data.stat()
        write_json({"size": st.st_size, "mtime_ns": st.st_mtime_ns, "n_samples": len(df)}, note)
        link_into_place(data, out_path)
        return "ok", len(df), None
    except PipelineError as err:
        return "error", _where_what(err), err.hint
    except Exception as err:  # a bug or an unforeseen file problem must not stop the other runs
        return "error", f"{raw_path}: unexpected {type(err).__name__}: {err}", "please report this together with the file"


def find_manifests(folder: str | Path) -> list[Path]:
    """The runs.csv of every participant folder added under ``folder`` (``<folder>/<id>/runs.csv``)."""
    folder = Path(folder)
    # dot-folders are add-participant's staging: never ingested
    return sorted(p for p in folder.glob("*/runs.csv") if not p.parent.name.startswith(".")) if folder.is_dir() else []


def ingest_manifest(
    runs_csv: str | Path | list[str | Path],
    participants_csv: str | Path | None,
    out_dir: str | Path,
    cfg: Any,
    road_cfg: Any,
    progress: bool = True,
    design: Any = None,
    cache_dir: str | Path | None = None,
) -> IngestSummary:
    """Validate and convert every run of ``runs_csv``; write ``out_dir/<run_id>.parquet`` and ``index.csv``.

    ``runs_csv`` may be a list of manifests (e.g. the main one plus one per added
    participant), each with its participants.csv beside it; a run id occurring in two of them
    is an error for both. Runs are processed in parallel (:func:`pipeline.parallel.map_runs`:
    ``cfg.workers`` processes, or a Dask cluster). Each run is written to the ingest cache
    (``cache_dir``, default :func:`pipeline.cache.stage_cache` ``("ingest")``) under its content
    key (raw bytes, metadata, parameters) and hard-linked into ``out_dir``; a run whose cache
    entry is intact is not redone. A run that fails writes nothing and is listed in the
    summary's ``failures``; the index, written last, lists the runs of this call's manifests
    that are ingested.
    """
    from pipeline.cache import file_digests, link_into_place, stage_cache
    from pipeline.io import write_csv
    from pipeline.parallel import map_runs

    from pipeline.experiment import DesignConfig
    from pipeline.road.geometry import check_road_files

    out_dir = Path(out_dir)
    design = design if design is not None else DesignConfig()
    factors = design.factors
    channel_sources(cfg)  # a mapping error concerns every run: stop before starting
    check_road_files(road_cfg, _effective_frame(cfg))  # so does a bad road file: one error, before any run is read
    manifests = list(runs_csv) if isinstance(runs_csv, (list, tuple)) else [runs_csv]
    runs: list[ManifestRun] = []
    for k, manifest in enumerate(manifests):
        runs += read_manifest(manifest, participants_csv if k == 0 else None, design=design)
    if len(manifests) > 1:
        mark_shared_files(runs, "runs.csv of " + ", ".join(str(m) for m in manifests))
    if not runs:
        raise PipelineError("the manifest lists no run", file=manifests[0],
                            hint="add one row per logged run (file, participant, day, the within factors, trial, training; "
                                 "see data/raw/README.md), with participants.csv beside it")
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

    cache = stage_cache("ingest", cache_dir)
    cache.mkdir(parents=True, exist_ok=True)  # out_dir is made by its first write (a failure then names the file)
    digests = file_digests([run.path for run in todo], cache / RAW_DIGESTS)
    road_digest = road_files_digest(road_cfg)
    keys = [run_key(digest, run.meta, cfg, road_cfg, road_digest) for run, digest in zip(todo, digests)]
    results: list[Any] = [None] * len(todo)
    tasks, positions = [], []
    for i, (run, key) in enumerate(zip(todo, keys)):
        out_path = out_dir / f"{run.meta.run_id}.parquet"
        cached = _cached_samples(cache, key)
        if cached is not None:
            link_into_place(_cache_entry(cache, key)[0], out_path)
            results[i] = ("cached", cached, None)
        else:
            tasks.append((run.path, key, run.meta, out_path, cache, cfg, road_cfg))
            positions.append(i)
    for i, result in zip(positions, map_runs(_ingest_task, tasks, workers=cfg.workers, desc="ingest", progress=progress)):
        results[i] = result

    index_rows = []
    for run, (status, value, hint) in zip(todo, results):
        if status in ("ok", "cached"):
            m = run.meta
            summary.ingested.append(m.run_id)
            if status == "cached":
                summary.cached.append(m.run_id)
            index_rows.append(dict(run_id=m.run_id, file=f"{m.run_id}.parquet", participant=m.participant, day=m.day,
                                   **{f: m.level(f) for f in factors}, trial=m.trial, training=m.training, group=m.group,
                                   synthetic=m.synthetic, n_samples=value, source_file=m.source_file))
        else:
            summary.failures.append(Failure(run.file_text, value, hint))
    index = pd.DataFrame(index_rows, columns=index_columns(factors))
    index["n_samples"] = index["n_samples"].astype(np.int64)
    write_csv(index, summary.index)
    return summary
