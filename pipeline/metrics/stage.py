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

import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.aggregate import aggregate_conditions
from pipeline.metrics.curves import curve_metric_columns

#: Run metadata columns put in front of the metric columns.
RUN_COLUMNS = ["run_id", "participant", "day", "hcr", "ff", "trial", "training", "group", "synthetic"]


def list_runs(runs_dir: str | Path) -> list[Path]:
    """The runs of ``runs_dir/index.csv`` (the last ingest), or every ``*.parquet`` without one."""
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


def metrics_of_run(path: str | Path, cfg: Any, segment_cfg: Any, road: Any, lane_width_m: float, car_width_m: float,
                   definition: str | None = None) -> tuple[dict, dict]:
    """Curve columns and all-definitions conflict columns of one canonical run file (dicts of arrays)."""
    from pipeline.schema import read_run
    from pipeline.segment import segment_run

    import pyarrow.parquet as pq

    from pipeline.metrics.curves import CHANNELS_USED

    try:
        present = set(pq.read_schema(path).names)
    except OSError as err:
        raise PipelineError(f"cannot read canonical run: {err}", file=path, hint="re-run `hsc ingest`") from None
    # x, y and psi are never used: not reading them saves a quarter of the read
    df, meta = read_run(path, columns=[c for c in CHANNELS_USED if c in present])
    try:
        segments = segment_run(df, segment_cfg, road)
        table, conflicts = curve_metric_columns(df, segments, cfg, lane_width_m, car_width_m, definition, all_definitions=True)
    except PipelineError as err:
        raise PipelineError(err.message, file=path, column=err.column, hint=err.hint) from None
    values = dict(run_id=meta.run_id, participant=meta.participant, day=meta.day, hcr=meta.hcr, ff=meta.ff,
                  trial=meta.trial, training=meta.training, group=meta.group, synthetic=meta.synthetic)
    with_meta = []
    for cols in (table, conflicts):
        n = len(cols["curve"])
        with_meta.append({**{k: [v] * n for k, v in values.items()}, **cols})
    return with_meta[0], with_meta[1]


def _metrics_of_run_star(args: tuple) -> tuple[dict, dict]:
    return metrics_of_run(*args)


def _concat_columns(parts: list[dict]) -> pd.DataFrame:
    if not parts:
        return pd.DataFrame()
    out = {k: np.concatenate([np.asarray(p[k], dtype=object if isinstance(p[k], list) else None) for p in parts]) for k in parts[0]}
    frame = pd.DataFrame(out)
    for col in ("day", "trial"):
        frame[col] = frame[col].astype(int)
    for col in ("training", "synthetic", "complete"):
        if col in frame:
            frame[col] = frame[col].astype(bool)
    frame["ff"] = pd.to_numeric(frame["ff"])
    return frame


def compute_metrics(files: list[Path], cfg: Any, segment_cfg: Any, road: Any, lane_width_m: float, car_width_m: float,
                    definition: str | None = None, workers: int | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Curve and conflict-definition tables of many runs, in parallel over runs."""
    workers = cfg.workers if workers is None else workers
    workers = workers or os.cpu_count() or 1
    jobs = [(f, cfg, segment_cfg, road, lane_width_m, car_width_m, definition) for f in files]
    if workers > 1 and len(files) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(files))) as pool:
            results = list(pool.map(_metrics_of_run_star, jobs, chunksize=max(1, len(jobs) // (4 * workers))))
    else:
        results = [_metrics_of_run_star(j) for j in jobs]
    return _concat_columns([r[0] for r in results]), _concat_columns([r[1] for r in results])


def run_metrics(runs_dir: str | Path, out: str | Path, cfg: Any, segment_cfg: Any, road_cfg: Any,
                definition: str | None = None, conditions_out: str | Path | None = None,
                workers: int | None = None) -> dict[str, Path]:
    """Compute and write the curve table, the all-definitions conflict table and the condition table.

    ``conditions_out`` defaults to ``condition_metrics.csv`` beside ``out``. The condition
    table is skipped (with no file written) when the runs hold no measured day-2 haptic curve.
    """
    from pipeline.io import write_csv, write_parquet
    from pipeline.road.geometry import road_from_config

    road = road_from_config(road_cfg)
    files = list_runs(runs_dir)
    table, conflicts = compute_metrics(files, cfg, segment_cfg, road, road_cfg.lane_width_m, road_cfg.car_width_m,
                                       definition, workers)
    out = Path(out)
    written = {"curve_metrics": write_parquet(table, out)}
    written["conflict_definitions"] = write_parquet(conflicts, out.with_name("curve_conflict_definitions.parquet"))
    conditions_out = Path(conditions_out) if conditions_out else out.with_name("condition_metrics.csv")
    if ((table["day"] == 2) & table["hcr"].notna() & ~table["training"].astype(bool)).any():
        written["condition_metrics"] = write_csv(aggregate_conditions(table, cfg.aggregate), conditions_out)
    return written
