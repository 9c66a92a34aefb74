"""File edge of the classify stage: every curve of every canonical run -> the class tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.classify.rules import classify_columns, off_road_limit_m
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

def curve_columns(factors: list[str]) -> list[str]:
    """Columns of ``curves.csv``: the run's identity with its level of each within factor (named by
    the design's ``factors``, between ``day`` and ``trial``), then the curve's class."""
    return ["participant", "day", *factors, "trial", "curve", "direction", "entry_side", "transitions",
            "class", "reason", "run_id", "training", "group", "synthetic", "station_start", "t_start"]


#: Notes beside ``curves.csv``: why a role-dependent table was left out (absent when there is none).
NOTES_NAME = "classify_notes.txt"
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
    from pipeline.schema import read_run_arrays, run_row
    from pipeline.segment import segment_columns, segment_run

    cfg, segment_cfg, road, limit, factors = shared
    columns = ["t", "station", "lateral"] + (["curvature"] if segment_cfg.source == "curvature" else [])
    channels, meta = read_run_arrays(path, columns=columns)
    try:
        segments = segment_columns(channels, segment_cfg, road)
        if segments is None:
            segments = segment_run(channels, segment_cfg, road)
        table = classify_columns(channels, segments, cfg, limit)
    except PipelineError as err:
        raise PipelineError(err.message, file=path, column=err.column, hint=err.hint) from None
    row = {k: v for k, v in run_row(meta).items() if k not in meta.condition}
    # the design's factors, each run with a value (None: a manual-session run, whose metadata may name none)
    row.update({f: meta.level(f) for f in factors})
    return {"meta": row, "columns": table}


#: Bump when the classes of the same run and parameters change, so earlier rows are redone.
CLASSIFY_VERSION = 1


def classify_runs(run_files: list[Path], cfg: Any, segment_cfg: Any, road: Any, road_cfg: Any,
                  previous: pd.DataFrame | None = None, factors: list[str] | None = None) -> pd.DataFrame:
    """Per-curve class table of several canonical runs (:func:`curve_columns`, then ``run_key``).

    ``run_key`` is the run's content key (its ingest key and the parameters); rows of
    ``previous`` (an earlier table) whose key equals the run's current key are reused.
    ``factors``: the design's within factors (default: those the first run's metadata names);
    a factor whose levels are all numbers is a float column.
    """
    from pipeline.cache import RUN_KEY, map_runs_reusing, run_keys, stack_rows
    from pipeline.schema import numeric_levels

    if factors is None:
        factors = run_factors(run_files)
    factors = list(factors)
    columns = curve_columns(factors)

    limit = off_road_limit_m(road_cfg, cfg)
    # no factors in the key: the ingest key in the run's source key covers its metadata, so a
    # design with other factors (other metadata once ingested) redoes the rows already
    keys = run_keys(run_files, cfg.model_dump(mode="json"), segment_cfg.model_dump(mode="json"),
                    road.curves.to_json(), limit, CLASSIFY_VERSION)
    (parts,), _ = map_runs_reusing(_classify_file, list(run_files), keys, previous, desc="classify",
                                   shared=(cfg, segment_cfg, road, limit, tuple(factors)))
    table = stack_rows(parts)
    if table is None:
        return pd.DataFrame(columns=columns + [RUN_KEY])
    # reindex, not select: rows kept from before a factor was declared have no column of it
    return numeric_levels(table.reindex(columns=columns + [RUN_KEY]), factors)


def run_factors(run_files: list[Path]) -> list[str]:
    """The within factors the runs' metadata names (``RunMeta.condition``): those of the first run
    that names any (ingest gives every run, manual ones too, a value or None for each factor)."""
    from pipeline.schema import read_run_meta

    for path in run_files:
        condition = read_run_meta(path).condition
        if condition:
            return list(condition)
    return []


def read_curves(path: str | Path, design: Any = None) -> pd.DataFrame:
    """A ``curves.csv`` written by :func:`run_classify`, with the types it was written with
    (factor columns as ``design`` declares their levels: text, or numbers for a numeric factor)."""
    text = {f: str for f in design.factors if not design.is_numeric(f)} if design is not None else {}
    return pd.read_csv(path, dtype={"participant": str, "run_id": str, "group": str, "direction": str,
                                    "entry_side": str, "reason": str, "run_key": str, **text})


def summarise(curves: pd.DataFrame, tie_rule: str = "later_run_then_lower", day2_runs: str = "all",
              design: Any = None, notes: list[str] | None = None) -> dict[str, pd.DataFrame]:
    """Driver classes, labels, reclassification and consistency tables from the curve table.

    ``tie_rule``: ``classify.dominant_tie``; ``day2_runs``: ``metrics.day2_runs`` (the runs of
    a day-2 condition the reclassification counts, as the objective analysis). ``design``
    (``params.design``) gives the within factors (default: the curve table's factor columns,
    :func:`pipeline.schema.table_factors`) and the roles: ``reclassification_shares`` needs
    ``design.roles.reference`` (without it, an empty table and a line in ``notes``, when
    given) and pools over ``design.roles.gain``.
    """
    from pipeline.classify.drivers import table_factors_of

    factors = design.factors if design is not None else table_factors_of(curves, None)
    reference = design.reference_factor if design is not None else None
    gain = design.gain_factor if design is not None else None
    groups = participant_groups(curves)
    classes = driver_classes(curves, tie_rule, factors=factors)
    by_driver = reclassification_by_driver(curves, classes, groups, tie_rule, day2_runs, factors=factors, design=design)
    labels = driver_labels(classes, groups)
    shares = reclassification_shares(curves, labels, tie_rule, day2_runs, factors=factors, reference=reference,
                                     gain=gain, design=design)
    if shares is None:
        shares = pd.DataFrame(columns=["label", "direction", "target_class", "n_drivers", "n_reclassified", "share"])
        if notes is not None:
            notes.append("no reclassification shares (reclassification_shares.csv is empty): design.roles.reference is null, "
                         "so no factor's levels are the reference trajectories whose classes drivers could take")
    elif gain is None and notes is not None:
        notes.append("reclassification shares not pooled over a gain: design.roles.gain is null")
    return {
        "driver_classes": classes,
        "driver_labels": labels,
        "reclassification": reclassification(by_driver, factors),
        "reclassification_drivers": by_driver,
        "consistency_by_group": consistency_by_group(classes, by_driver, groups, factors),
        "table_xv": table_xv(curves, classes, labels, day2_runs, factors=factors, design=design),
        "reclassification_shares": shares,
    }


def run_classify(runs_dir: str | Path, out: str | Path, cfg: Any, segment_cfg: Any, road: Any, road_cfg: Any,
                 reuse: bool = True, day2_runs: str = "all", cache_dir: str | Path | None = None,
                 design: Any = None) -> dict[str, pd.DataFrame]:
    """Classify every run ``runs_dir/*.parquet``; write ``out`` and the summaries beside it.

    With ``reuse``, the rows of runs whose content key is unchanged are taken from the stage's
    cache folder (``cache_dir``, default :func:`pipeline.cache.stage_cache` ``("classify")``).
    ``day2_runs``: ``metrics.day2_runs`` (the day-2 reclassification follows it). ``design``
    (``params.design``): the within factors (the condition columns) and roles (:func:`summarise`;
    default: the factors the runs' metadata names, no roles). Why a table was left out is
    returned under ``notes`` (a list of lines) and written to :data:`NOTES_NAME` beside ``out``
    (removed when there is nothing to say).
    """
    from pipeline.cache import read_previous, stage_cache, write_rows
    from pipeline.io import write_csv
    from pipeline.schema import list_runs

    files = list_runs(runs_dir)
    kept = stage_cache("classify", cache_dir) / "curves.pkl"
    previous = read_previous(kept) if reuse else None
    curves = classify_runs(files, cfg, segment_cfg, road, road_cfg, previous,
                           factors=design.factors if design is not None else None)
    write_rows(curves, kept)
    notes: list[str] = []
    tables = {"curves": curves, **summarise(curves, cfg.dominant_tie, day2_runs, design=design, notes=notes)}
    out = Path(out)
    write_csv(curves, out)
    for key, name in OUTPUT_NAMES.items():
        write_csv(tables[key], out.with_name(name))
    write_notes(notes, out.with_name(NOTES_NAME))
    tables["notes"] = notes
    return tables


def write_notes(notes: list[str], path: Path) -> None:
    """One line per note into ``path``; no file when there is none (a stale one is removed)."""
    from pipeline.io import write_text

    if notes:
        write_text("".join(f"{line}\n" for line in notes), path)
    else:
        path.unlink(missing_ok=True)
