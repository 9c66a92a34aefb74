"""File edge of the classify stage: every curve of every canonical run -> the class tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.classify.classify import classify_run, off_road_limit_m
from pipeline.classify.drivers import (
    consistency_by_group,
    driver_classes,
    driver_labels,
    participant_groups,
    reclassification,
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
}


def _classify_file(job: tuple) -> pd.DataFrame:
    """Per-curve classes of one canonical run file, with its metadata columns."""
    from pipeline.schema import read_run
    from pipeline.segment import segment_run

    path, cfg, segment_cfg, road, limit = job
    columns = ["t", "station", "lateral"] + (["curvature"] if segment_cfg.source == "curvature" else [])
    df, meta = read_run(path, columns=columns)
    try:
        table = classify_run(df, segment_run(df, segment_cfg, road), cfg, limit)
    except PipelineError as err:
        raise PipelineError(err.message, file=path, column=err.column, hint=err.hint) from None
    for key in ("participant", "day", "hcr", "ff", "trial", "run_id", "training", "group", "synthetic"):
        table[key] = getattr(meta, key)
    return table


def classify_runs(run_files: list[Path], cfg: Any, segment_cfg: Any, road: Any, road_cfg: Any) -> pd.DataFrame:
    """Per-curve class table of several canonical runs (:data:`CURVE_COLUMNS`)."""
    from pipeline.parallel import map_runs

    limit = off_road_limit_m(road_cfg, cfg)
    tables = map_runs(_classify_file, [(path, cfg, segment_cfg, road, limit) for path in run_files], desc="classify")
    if not tables:
        return pd.DataFrame(columns=CURVE_COLUMNS)
    return pd.concat(tables, ignore_index=True)[CURVE_COLUMNS]


def summarise(curves: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Driver classes, labels, reclassification and consistency tables from the curve table."""
    groups = participant_groups(curves)
    classes = driver_classes(curves)
    by_driver = reclassification_by_driver(curves, classes, groups)
    return {
        "driver_classes": classes,
        "driver_labels": driver_labels(classes, groups),
        "reclassification": reclassification(by_driver),
        "reclassification_drivers": by_driver,
        "consistency_by_group": consistency_by_group(classes, by_driver, groups),
    }


def run_classify(runs_dir: str | Path, out: str | Path, cfg: Any, segment_cfg: Any, road: Any, road_cfg: Any) -> dict[str, pd.DataFrame]:
    """Classify every run ``runs_dir/*.parquet``; write ``out`` and the summaries beside it."""
    from pipeline.io import write_csv

    from pipeline.schema import list_runs

    files = list_runs(runs_dir)
    curves = classify_runs(files, cfg, segment_cfg, road, road_cfg)
    tables = {"curves": curves, **summarise(curves)}
    out = Path(out)
    write_csv(curves, out)
    for key, name in OUTPUT_NAMES.items():
        write_csv(tables[key], out.with_name(name))
    return tables
