"""File edge of the metrics stage: canonical runs -> curve table -> condition table.

Outputs of :func:`run_metrics`:

* ``curve_metrics.parquet``: one row per run x curve x phase under the chosen conflict
  definition (columns in docs/metrics.md);
* ``curve_conflict_definitions.parquet`` beside it: the conflict columns under every
  definition of ``DEFINITIONS`` (long format; the objective stage compares the definitions);
* ``condition_metrics.csv``: the aggregation per participant x condition x direction x phase
  over the measured day-2 curves.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.aggregate import aggregate_conditions
from pipeline.schema import list_runs, numeric_levels, run_row, table_factors



def metrics_of_run(path: str | Path, cfg: Any, segment_cfg: Any, road: Any, lane_width_m: float, car_width_m: float,
                   definition: str | None = None, entropy_alpha_deg: float | None = None) -> tuple[dict, dict]:
    """Curve columns and all-definitions conflict columns of one canonical run file (dicts of
    arrays; the run's metadata, :func:`pipeline.schema.run_row`, as one value each)."""
    return metrics_of_runs([path], cfg, segment_cfg, road, lane_width_m, car_width_m, definition, [entropy_alpha_deg])[0]


def metrics_of_runs(paths: list[str | Path], cfg: Any, segment_cfg: Any, road: Any, lane_width_m: float,
                    car_width_m: float, definition: str | None = None,
                    entropy_alphas_deg: list[float | None] | None = None) -> list[tuple[dict, dict]]:
    """:func:`metrics_of_run` of several run files, their metrics computed together
    (:func:`~pipeline.metrics.batch.curve_metric_columns_of_runs`: the same values, ~15 %
    cheaper per run). An error names the file it comes from."""
    from pipeline.metrics.batch import MetricRun, RunsEndToEnd, curve_metric_columns_of_runs
    from pipeline.metrics.phase_metrics import CHANNELS_USED, CONTROLLER_CHANNELS
    from pipeline.schema import median_time_step_s, read_runs_end_to_end
    from pipeline.segment import segment_columns, segment_run

    alphas = entropy_alphas_deg if entropy_alphas_deg is not None else [None] * len(paths)
    # x, y and psi are never used: not reading them saves a quarter of the read; a manual run
    # has no controller torques
    laid, lengths, channels_of_run, run_metas = read_runs_end_to_end(paths, list(CHANNELS_USED), optional=CONTROLLER_CHANNELS)
    runs, metas = [], []
    for path, alpha, channels, meta in zip(paths, alphas, channels_of_run, run_metas, strict=True):
        try:
            dt = median_time_step_s(channels["t"]) if len(channels["t"]) > 1 else None
            segments = segment_columns(channels, segment_cfg, road, median_dt_s=dt)
            if segments is None:
                segments = segment_run(channels, segment_cfg, road)
        except PipelineError as err:
            raise PipelineError(err.message, file=path, column=err.column, hint=err.hint) from None
        runs.append(MetricRun(channels, segments, alpha, dt))
        metas.append(run_row(meta))
    try:
        columns = curve_metric_columns_of_runs(runs, cfg, lane_width_m, car_width_m, definition, all_definitions=True,
                                               end_to_end=RunsEndToEnd(laid, lengths))
    except PipelineError as err:
        if len(runs) > 1:  # find the run it belongs to: each alone, the first bad one raises with its file
            for path, alpha in zip(paths, alphas):
                metrics_of_run(path, cfg, segment_cfg, road, lane_width_m, car_width_m, definition, alpha)
        raise PipelineError(err.message, file=paths[0] if len(paths) == 1 else None, column=err.column, hint=err.hint) from None
    return [({"meta": values, "columns": table}, {"meta": values, "columns": conflicts})
            for values, (table, conflicts) in zip(metas, columns)]


#: Bump when the metrics of the same run and parameters change, so earlier results are redone.
METRICS_VERSION = 2


def _stage_key_parts(cfg: Any, segment_cfg: Any, road: Any, lane_width_m: float, car_width_m: float,
                     definition: str | None) -> tuple:
    return (cfg.model_dump(mode="json", exclude={"workers"}), segment_cfg.model_dump(mode="json"), road.curves.to_json(),
            lane_width_m, car_width_m, definition, METRICS_VERSION)


def _participant_alpha(paths: list[Path], shared: tuple) -> float | None:
    """alpha [deg] of one participant's pooled baseline runs (None without a usable run)."""
    import numpy as np

    from pipeline.metrics.phase_metrics import sample_rate_hz
    from pipeline.metrics.driving import entropy_alpha, steering_prediction_errors
    from pipeline.schema import read_run_arrays

    interval_s, percentile = shared
    errors = []
    for path in paths:
        channels, _ = read_run_arrays(path, columns=["t", "steer"])
        if len(channels["t"]) < 2:
            continue
        steer_deg = np.degrees(channels["steer"])
        errors.append(steering_prediction_errors(steer_deg, sample_rate_hz(channels["t"]), interval_s))
    return float(entropy_alpha(np.concatenate(errors), percentile)) if errors else None


def baseline_entropy_alphas(files: list[Path], cfg: Any, workers: int | None = None) -> dict[str, float]:
    """participant -> alpha [deg] of the steering entropy (``metrics.entropy_baseline: manual``).

    alpha = the ``entropy_alpha_percentile`` of |prediction error| pooled over the
    participant's measured runs without controller (manual session, not training), each whole run
    resampled from its first sample (:func:`pipeline.metrics.driving.steering_prediction_errors`).
    A participant's alpha is kept in the metrics cache folder (``entropy_alphas.json``) by the
    content keys of their runs, the two parameters and the code: adding a participant, or a
    sensitivity reading that leaves them alone, does not read every manual run again.
    """
    import json

    from pipeline.cache import code_key, content_key, run_source_key, stage_cache
    from pipeline.io import write_json
    from pipeline.parallel import map_runs
    from pipeline.schema import read_run_meta

    by_participant: dict[str, list[Path]] = {}
    for path in files:
        meta = read_run_meta(path)
        if meta.haptic or meta.training:
            continue
        by_participant.setdefault(str(meta.participant), []).append(path)
    kept_file = stage_cache("metrics") / "entropy_alphas.json"
    try:
        kept = json.loads(kept_file.read_text())
        kept = kept if isinstance(kept, dict) else {}
    except (OSError, ValueError):
        kept = {}
    alphas: dict[str, float] = {}
    todo: list[tuple[str, str, list[Path]]] = []
    for participant, paths in by_participant.items():
        key = content_key("entropy alpha", code_key(), [run_source_key(f) for f in paths],
                          cfg.entropy_interval_s, cfg.entropy_alpha_percentile)
        if isinstance(kept.get(key), float):
            alphas[participant] = kept[key]
        else:
            todo.append((participant, key, paths))
    computed = map_runs(_participant_alpha, [paths for _, _, paths in todo], workers=cfg.workers if workers is None else workers,
                        desc="entropy baselines", progress=False, shared=(cfg.entropy_interval_s, cfg.entropy_alpha_percentile))
    new = 0
    for (participant, key, _), alpha in zip(todo, computed):
        if alpha is not None:
            alphas[participant] = kept[key] = alpha
            new += 1
    if new:
        kept_file.parent.mkdir(parents=True, exist_ok=True)
        write_json(kept, kept_file)
    return alphas


def _import_filters() -> None:
    import scipy.signal  # noqa: F401  (~1 s: once here, not in every forked worker)


def _metrics_task(jobs: list[tuple], shared: tuple) -> list[tuple[Any, Any]]:
    from pipeline.cache import ChunkRows

    cfg, segment_cfg, road, lane_width_m, car_width_m, definition = shared
    rows = metrics_of_runs([path for path, _ in jobs], cfg, segment_cfg, road, lane_width_m, car_width_m, definition,
                           [alpha for _, alpha in jobs])
    # the chunk's rows stacked once here: one pickle of each table's columns for the whole chunk
    tables, conflicts = (ChunkRows([run[t] for run in rows]).of_runs() for t in (0, 1))
    return list(zip(tables, conflicts))


def _concat(parts: list) -> pd.DataFrame:
    from pipeline.cache import stack_rows

    frame = stack_rows(parts)
    if frame is None:
        return pd.DataFrame()
    for col in ("day", "trial"):
        frame[col] = frame[col].astype(int)
    for col in ("training", "synthetic", "complete"):
        if col in frame:
            frame[col] = frame[col].astype(bool)
    return numeric_levels(frame, table_factors(frame))


def compute_metrics(files: list[Path], cfg: Any, segment_cfg: Any, road: Any, lane_width_m: float, car_width_m: float,
                    definition: str | None = None, workers: int | None = None,
                    previous: tuple[pd.DataFrame, pd.DataFrame] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Curve and conflict-definition tables of many runs, in parallel over runs.

    Every row carries its run's content key (``run_key``: the run's ingest key -- raw bytes +
    ingest parameters, stored in its file by ``hsc ingest``; the file's digest when absent --
    and the parameters, :func:`pipeline.cache.run_keys`). Rows of ``previous`` (the tables
    of an earlier call) whose key equals the run's current key are reused, so only new or
    changed runs are computed (:func:`pipeline.cache.map_runs_reusing`).
    """
    import sys

    from pipeline.cache import map_runs_reusing, run_keys

    workers = cfg.workers if workers is None else workers
    from pipeline.cache import content_key
    from pipeline.schema import read_run_meta

    keys = run_keys(files, *_stage_key_parts(cfg, segment_cfg, road, lane_width_m, car_width_m, definition))
    if cfg.entropy_baseline == "manual":
        # the participant's baseline alpha is an input of each of their runs' entropies
        by_participant = baseline_entropy_alphas(files, cfg, workers)
        alphas = [by_participant.get(str(read_run_meta(f).participant), float("nan")) for f in files]
        keys = [content_key(k, a) for k, a in zip(keys, alphas)]
    else:
        alphas = [None] * len(files)
    (tables, conflicts), n_computed = map_runs_reusing(
        _metrics_task, list(zip(files, alphas)), keys, previous, tables=2, workers=workers, desc="metrics",
        shared=(cfg, segment_cfg, road, lane_width_m, car_width_m, definition), prepare=_import_filters, batched=True)
    if n_computed < len(files):
        print(f"hsc metrics: {n_computed} run(s) computed, {len(files) - n_computed} up to date", file=sys.stderr)
    return _concat(tables), _concat(conflicts)


def run_metrics(runs_dir: str | Path, out: str | Path, cfg: Any, segment_cfg: Any, road_cfg: Any,
                definition: str | None = None, conditions_out: str | Path | None = None,
                workers: int | None = None, reuse: bool = True, frame: Any = None,
                cache_dir: str | Path | None = None) -> dict[str, Path]:
    """Compute and write the curve table, the all-definitions conflict table and the condition table.

    ``conditions_out`` defaults to ``condition_metrics.csv`` beside ``out``. The condition
    table is skipped (with no file written) when the runs hold no measured day-2 haptic curve.
    With ``reuse``, the rows of runs whose content key is unchanged are taken from the stage's
    cache folder (``cache_dir``, default :func:`pipeline.cache.stage_cache` ``("metrics")``);
    the outputs themselves are never read back.
    """
    from pipeline.io import write_csv, write_parquet
    from pipeline.road.geometry import road_from_config

    road = road_from_config(road_cfg, frame)
    files = list_runs(runs_dir)
    out = Path(out)
    conflicts_out = out.with_name("curve_conflict_definitions.parquet")
    from pipeline.cache import read_previous, stage_cache, write_rows

    cache = stage_cache("metrics", cache_dir)
    kept = cache / "curve_metrics.pkl", cache / "curve_conflict_definitions.pkl"
    previous = (read_previous(kept[0]), read_previous(kept[1])) if reuse else None
    table, conflicts = compute_metrics(files, cfg, segment_cfg, road, road_cfg.lane_width_m, road_cfg.car_width_m,
                                       definition, workers, previous=previous)
    write_rows(table, kept[0])
    write_rows(conflicts, kept[1])
    written = {"curve_metrics": write_parquet(table, out)}
    written["conflict_definitions"] = write_parquet(conflicts, conflicts_out)
    conditions_out = Path(conditions_out) if conditions_out else out.with_name("condition_metrics.csv")
    factors = table_factors(table)
    if factors and (table[factors].notna().any(axis=1) & ~table["training"].astype(bool)).any():
        written["condition_metrics"] = write_csv(aggregate_conditions(table, cfg.aggregate, day2_runs=cfg.day2_runs,
                                                                      factors=factors), conditions_out)
    return written
