"""Curve segmentation (METHOD.md section 3): where each curve starts, and its two phases.

Curve start = start of the entry clothoid, where |curvature| first rises (``curve_start:
clothoid_start``, default), or the start of the constant-radius arc (``arc_start``); both are
**choices** of METHOD.md section 3. Each curve gets a *prepositioning* phase (the
``prepositioning_s`` seconds before its start) and a *curve* phase (the ``curve_s`` seconds
from its start, ``curve_window: fixed_s``; or up to the time the car reaches the curve's end,
the end of the exit clothoid, ``to_curve_end``). ``t_start`` is the time of the curve-phase
start; ``station_start`` / ``station_end`` stay the curve's geometric start and end (the
HCR profiles are placed by them). The phases are time windows; their sample rows are

* prepositioning = rows ``[i_prep_start, i_curve_start)``: ``t_prep_start <= t < t_start``
* curve          = rows ``[i_curve_start, i_curve_end)``: ``t_start <= t < t_curve_end``

Two sources of curve starts:

``road``
    The road's ``station_start`` of every curve whose start the log reaches; the crossing time
    is interpolated linearly between the two samples whose logged ``station`` brackets it.
``curvature``
    The logged curvature alone: stretches where ``|curvature| > curvature_threshold`` with one
    sign, at least ``min_curve_length_m`` long; direction from the sign. The threshold is
    crossed a little after the clothoid starts (0.8 m for 1e-4 1/m on the default road), so by
    default (``onset: extrapolate``) the start is where a straight line fitted to |curvature|
    against station on the entry edge (samples from the threshold up to
    ``onset_fit_fraction`` of the curve's peak) reaches zero: exact for a clothoid, unbiased
    under noise. The end is found the same way on the exit edge. ``onset: threshold`` uses
    the threshold crossings themselves. The arc start (``curve_start: arc_start``) is where
    the straight line fitted to the entry edge reaches the plateau, the median |curvature| of
    the samples at or above ``onset_fit_fraction`` of the peak (both onsets).

On the default road both sources give the same starts (tested).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.road.curves import curves_from_curvature
from pipeline.road.geometry import Road, default_road
from pipeline.schema import median_time_step_s, numeric_levels, run_row, run_row_columns, table_factors

#: Columns of :func:`segment_run`'s table, in order.
SEGMENT_COLUMNS = [
    "curve", "direction", "station_start", "station_end", "t_start", "t_prep_start", "t_curve_end",
    "i_prep_start", "i_curve_start", "i_curve_end", "complete",
]


def segment_run(df: pd.DataFrame, cfg: Any, road: Road | None = None) -> pd.DataFrame:
    """One row per curve of a canonical run (columns ``t``, ``station``, ``curvature``, ...).

    Parameters
    ----------
    df : canonical run; ``t`` strictly increasing.
    cfg : the ``segment`` section of params (:class:`pipeline.segment.config.Config`).
    road : road geometry; source ``road`` uses :func:`default_road` when None, source
        ``curvature`` uses it only to number the curves as on the road.

    Returns
    -------
    DataFrame with :data:`SEGMENT_COLUMNS`. Curves whose start lies outside the logged
    station range are left out; ``complete`` says whether both windows lie inside the log
    (to half a sample period).
    """
    columns = segment_columns(df, cfg, road)
    return _empty() if columns is None else pd.DataFrame(columns)


def _road_curve_arrays(road: Road) -> tuple[np.ndarray, ...]:
    # the road's curve table as arrays, once per road: column access of a DataFrame costs more
    # than segmenting a run, and the per-run stages segment thousands of them
    cached = getattr(road, "_segment_arrays", None)
    if cached is None:
        c = road.curves
        cached = (c["curve"].to_numpy(dtype=int), c["direction"].to_numpy(dtype=object),
                  c["station_start"].to_numpy(dtype=float), c["station_end"].to_numpy(dtype=float),
                  c["clothoid_m"].to_numpy(dtype=float))
        object.__setattr__(road, "_segment_arrays", cached)
    return cached


def segment_columns(df: Any, cfg: Any, road: Road | None = None, median_dt_s: float | None = None) -> dict[str, np.ndarray] | None:
    """:func:`segment_run` as a dict of column arrays (None for a run of fewer than 2 samples).

    ``df`` is a DataFrame or a mapping of channel arrays; the per-run stages call this rather
    than :func:`segment_run` because building a DataFrame per run costs more than the
    segmentation itself. ``median_dt_s``: the run's median time step when the caller has it
    (the metrics need it too; the median is ~40 % of the segmentation's time).
    """
    need = ["t", "station"] + (["curvature"] if cfg.source == "curvature" else [])
    for col in need:
        if col not in df:
            raise PipelineError("channel missing for segmentation", column=col, hint="segment canonical runs written by `hsc ingest`")
    t = np.asarray(df["t"], dtype=float)
    station = np.asarray(df["station"], dtype=float)
    if t.size < 2:
        return None

    if cfg.source == "road":
        road = road if road is not None else default_road()
        number, direction, s_start, s_end, clothoid_m = _road_curve_arrays(road)
        reached = (s_start >= station[0]) & (s_start <= station.max())
        number, direction, s_start, s_end = number[reached], direction[reached], s_start[reached], s_end[reached]
        clothoid = np.minimum(clothoid_m[reached], (s_end - s_start) / 2)
        s_arc = s_start + clothoid
    else:
        curvature = np.asarray(df["curvature"], dtype=float)
        s_start, s_end, sign, s_arc = curves_from_curvature(station, curvature, cfg, arc_start=True)
        direction = np.where(sign > 0, "left", "right").astype(object)
        number = np.arange(1, s_start.size + 1)
        if road is not None and s_start.size:
            on_road = road.curve_at((s_start + s_end) / 2)
            if np.all(on_road > 0) and np.unique(on_road).size == on_road.size:
                number = on_road.astype(int)

    s_phase = s_arc if cfg.curve_start == "arc_start" else s_start
    s_max = station.max()
    reached = s_phase <= s_max
    if cfg.curve_window == "to_curve_end":
        # both stations in one search of the run (the running maximum of a whole run is the cost)
        t_both = time_at_station(t, station, np.minimum(np.concatenate([s_phase, s_end]), s_max))
        t_start = np.where(reached, t_both[:s_phase.size], np.inf)
        t_curve_end = np.where(s_end <= s_max, t_both[s_phase.size:], np.inf)
    else:
        t_start = np.where(reached, time_at_station(t, station, np.minimum(s_phase, s_max)), np.inf)
        t_curve_end = t_start + cfg.curve_s
    t_prep_start = t_start - cfg.prepositioning_s
    half_dt = 0.5 * (median_time_step_s(t) if median_dt_s is None else median_dt_s)
    return {
        "curve": number.astype(int),
        "direction": direction,
        "station_start": s_start,
        "station_end": s_end,
        "t_start": t_start,
        "t_prep_start": t_prep_start,
        "t_curve_end": t_curve_end,
        "i_prep_start": np.searchsorted(t, t_prep_start, side="left"),
        "i_curve_start": np.searchsorted(t, t_start, side="left"),
        "i_curve_end": np.searchsorted(t, t_curve_end, side="left"),
        "complete": (t_prep_start >= t[0] - half_dt) & (t_curve_end <= t[-1] + half_dt),
    }


def phase_slices(row: Any) -> dict[str, slice]:
    """Row slices of a curve's phases, from a row of :func:`segment_run`'s table.

    ``row`` may be a pandas Series, a mapping or a namedtuple (``itertuples``).
    """
    get = row.__getitem__ if isinstance(row, (Mapping, pd.Series)) else lambda k: getattr(row, k)
    i0, i1, i2 = (int(get(k)) for k in ("i_prep_start", "i_curve_start", "i_curve_end"))
    return {"prepositioning": slice(i0, i1), "curve": slice(i1, i2)}


def time_at_station(t: np.ndarray, station: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Time at which the car first reaches each station in ``s`` (linear between samples).

    ``s`` must lie within ``[station[0], max(station)]``. A backwards step in station (noise
    when nearly stopped) cannot create an earlier crossing: the first sample whose running
    maximum reaches ``s`` is used.
    """
    s = np.asarray(s, dtype=float)
    running_max = np.maximum.accumulate(station)
    i = np.searchsorted(running_max, s, side="left")
    i = np.clip(i, 1, t.size - 1)
    s0, s1 = station[i - 1], station[i]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(s1 > s0, (s - s0) / (s1 - s0), 1.0)
    frac = np.clip(frac, 0.0, 1.0)
    result = t[i - 1] + frac * (t[i] - t[i - 1])
    return np.where(s <= station[0], t[0], result)


def _empty() -> pd.DataFrame:
    return pd.DataFrame({c: pd.Series(dtype=d) for c, d in zip(SEGMENT_COLUMNS, [
        int, object, float, float, float, float, float, int, int, int, bool])})


# -- file edge -----------------------------------------------------------------------------

#: Bump when the segmentation of the same run and parameters changes, so earlier rows are redone.
SEGMENT_VERSION = 1


def _segment_file(path: Path, shared: tuple) -> dict:
    """Per-curve table of one canonical run file, as run rows (:func:`pipeline.cache.stack_rows`)."""
    from pipeline.schema import read_run_arrays

    cfg, road = shared
    columns = ["t", "station"] + (["curvature"] if cfg.source == "curvature" else [])
    channels, meta = read_run_arrays(path, columns=columns)
    try:
        seg = segment_columns(channels, cfg, road)
        if seg is None:
            seg = {c: _empty()[c].to_numpy() for c in SEGMENT_COLUMNS}
    except PipelineError as err:
        raise PipelineError(err.message, file=path, column=err.column, hint=err.hint) from None
    return {"meta": run_row(meta), "columns": seg}


def segment_keys(run_files: list[Path], cfg: Any, road: Road | None = None) -> list[str]:
    """Content key of each run's segmentation (its ingest key, ``cfg``, the road's curves)."""
    from pipeline.cache import run_keys

    curves = (road if road is not None else default_road()).curves.to_json()
    return run_keys(run_files, cfg.model_dump(mode="json"), curves, SEGMENT_VERSION)


def segment_runs(run_files: list[Path], cfg: Any, road: Road | None = None,
                 previous: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per-curve table of several canonical run files, run metadata columns in front and the
    run's content key (``run_key``) last. Rows of ``previous`` (an earlier table) whose key
    equals the run's current key are reused instead of re-reading the run."""
    from pipeline.cache import RUN_KEY, map_runs_reusing, stack_rows

    keys = segment_keys(run_files, cfg, road)
    (parts,), _ = map_runs_reusing(_segment_file, list(run_files), keys, previous, desc="segment", shared=(cfg, road))
    table = stack_rows(parts)
    if table is None:
        return pd.DataFrame(columns=run_row_columns([]) + SEGMENT_COLUMNS + [RUN_KEY])
    return numeric_levels(table, table_factors(table))


def read_segments(path: str | Path, design: Any = None) -> pd.DataFrame:
    """A table written by :func:`run_segment`, with the types it was written with (factor
    columns as ``design`` declares their levels: text or numbers)."""
    text_factors = {f: str for f in design.factors if not design.is_numeric(f)} if design is not None else {}
    return pd.read_csv(path, dtype={"participant": str, "run_id": str, "group": str, "direction": str,
                                    "run_key": str, **text_factors})


def run_segment(runs_dir: str | Path, out: str | Path, cfg: Any, road: Road | None = None,
                reuse: bool = True, cache_dir: str | Path | None = None) -> pd.DataFrame:
    """Segment the canonical runs of ``runs_dir`` and write the per-curve table to ``out`` (CSV).

    The runs are those listed in ``runs_dir/index.csv`` (written by ``hsc ingest``) or, without
    an index, every ``runs_dir/*.parquet``. With ``reuse``, the rows of runs whose content key
    is unchanged are taken from the stage's cache folder (``cache_dir``, default
    :func:`pipeline.cache.stage_cache` ``("segment")``) instead of recomputed; ``out`` itself is
    never read back.
    """
    from pipeline.cache import read_previous, stage_cache, write_rows
    from pipeline.io import write_csv
    from pipeline.schema import list_runs

    files = list_runs(runs_dir)
    kept = stage_cache("segment", cache_dir) / "segments.pkl"
    previous = read_previous(kept) if reuse else None
    table = segment_runs(files, cfg, road, previous)
    write_rows(table, kept)
    write_csv(table, out)
    return table
