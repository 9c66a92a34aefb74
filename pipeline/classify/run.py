"""File edge of the classify stage: every curve of every canonical run -> the class tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.classify.classify import classify_columns, off_road_limit_m
from pipeline.classify.drivers import (
    consistency_by_group,
    driver_classes,
    driver_labels,
    participant_groups,
    reclassification,
    reclassification_shares,
    table_xv,
    reclassification_by_driver,
)
from pipeline.errors import PipelineError

CURVE_COLUMNS = ["participant", "day", "hcr", "ff", "trial", "curve", "direction", "entry_side", "transitions",
                 "class", "reason", "run_id", "training", "group", "synthetic", "station_start", "t_start"]
#: File names written beside ``curves.csv``.
OUTPUT_NAMES = {
    "driver_classes": "driver_classes.csv",
    "driver_labels": "driver_labels.csv",
    "reclassification": "reclassification.csv",
    "reclassification_drivers": "reclassification_drivers.csv",
    "consistency_by_group": "consistency_by_group.csv",
    "table_xv": "classification_table_xv.csv",
    "reclassification_shares": "reclassification_shares.csv",
}


def _classify_file(path: Path, shared: tuple) -> dict:
    """Per-curve classes of one canonical run file, as run rows (:func:`pipeline.cache.stack_rows`)."""
    from pipeline.schema import read_run_arrays
    from pipeline.segment import META_COLUMNS, segment_columns, segment_run

    cfg, segment_cfg, road, limit = shared
    columns = ["t", "station", "lateral"] + (["curvature"] if segment_cfg.source == "curvature" else [])
    channels, meta = read_run_arrays(path, columns=columns)
    try:
        segments = segment_columns(channels, segment_cfg, road)
        if segments is None:
            segments = segment_run(channels, segment_cfg, road)
        table = classify_columns(channels, segments, cfg, limit)
    except PipelineError as err:
        raise PipelineError(err.message, file=path, column=err.column, hint=err.hint) from None
    return {"meta": {key: getattr(meta, key) for key in META_COLUMNS}, "columns": table}


#: Bump when the classes of the same run and parameters change, so earlier rows are redone.
CLASSIFY_VERSION = 1


def classify_runs(run_files: list[Path], cfg: Any, segment_cfg: Any, road: Any, road_cfg: Any,
                  previous: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per-curve class table of several canonical runs (:data:`CURVE_COLUMNS`, then ``run_key``).

    ``run_key`` is the run's content key (its ingest key and the parameters); rows of
    ``previous`` (an earlier table) whose key equals the run's current key are reused.
    """
    from pipeline.cache import RUN_KEY, map_runs_reusing, run_keys, stack_rows

    limit = off_road_limit_m(road_cfg, cfg)
    keys = run_keys(run_files, cfg.model_dump(mode="json"), segment_cfg.model_dump(mode="json"),
                    road.curves.to_json(), limit, CLASSIFY_VERSION)
    (parts,), _ = map_runs_reusing(_classify_file, list(run_files), keys, previous, desc="classify",
                                   shared=(cfg, segment_cfg, road, limit))
    table = stack_rows(parts)
    if table is None:
        return pd.DataFrame(columns=CURVE_COLUMNS + [RUN_KEY])
    return table[CURVE_COLUMNS + [RUN_KEY]]


def read_curves(path: str | Path) -> pd.DataFrame:
    """A ``curves.csv`` written by :func:`run_classify`, with the types it was written with."""
    return pd.read_csv(path, dtype={"participant": str, "run_id": str, "hcr": str, "group": str, "direction": str,
                                    "entry_side": str, "reason": str, "run_key": str})


def summarise(curves: pd.DataFrame, tie_rule: str = "later_run_then_lower", day2_runs: str = "all") -> dict[str, pd.DataFrame]:
    """Driver classes, labels, reclassification and consistency tables from the curve table.

    ``tie_rule``: ``classify.dominant_tie``; ``day2_runs``: ``metrics.day2_runs`` (the runs of
    a day-2 condition the reclassification counts, as the objective analysis).
    """
    groups = participant_groups(curves)
    classes = driver_classes(curves, tie_rule)
    by_driver = reclassification_by_driver(curves, classes, groups, tie_rule, day2_runs)
    labels = driver_labels(classes, groups)
    return {
        "driver_classes": classes,
        "driver_labels": labels,
        "reclassification": reclassification(by_driver),
        "reclassification_drivers": by_driver,
        "consistency_by_group": consistency_by_group(classes, by_driver, groups),
        "table_xv": table_xv(curves, classes, labels, day2_runs),
        "reclassification_shares": reclassification_shares(curves, labels, tie_rule, day2_runs),
    }


def run_classify(runs_dir: str | Path, out: str | Path, cfg: Any, segment_cfg: Any, road: Any, road_cfg: Any,
                 reuse: bool = True, day2_runs: str = "all", cache_dir: str | Path | None = None) -> dict[str, pd.DataFrame]:
    """Classify every run ``runs_dir/*.parquet``; write ``out`` and the summaries beside it.

    With ``reuse``, the rows of runs whose content key is unchanged are taken from the stage's
    cache folder (``cache_dir``, default :func:`pipeline.cache.stage_cache` ``("classify")``).
    ``day2_runs``: ``metrics.day2_runs`` (the day-2 reclassification follows it).
    """
    from pipeline.cache import read_previous, stage_cache, write_rows
    from pipeline.io import write_csv
    from pipeline.schema import list_runs

    files = list_runs(runs_dir)
    kept = stage_cache("classify", cache_dir) / "curves.pkl"
    previous = read_previous(kept) if reuse else None
    curves = classify_runs(files, cfg, segment_cfg, road, road_cfg, previous)
    write_rows(curves, kept)
    tables = {"curves": curves, **summarise(curves, cfg.dominant_tie, day2_runs)}
    out = Path(out)
    write_csv(curves, out)
    for key, name in OUTPUT_NAMES.items():
        write_csv(tables[key], out.with_name(name))
    return tables
