"""File edge of the sensitivity stage: the headline quantities under each alternative reading.

For the default parameters and then for each reading of ``sensitivity.readings`` (one option
changed at a time, ``model_copy(update=...)`` of its section), the stages' own functions are
called on the canonical runs -- :func:`pipeline.classify.tables.classify_runs` and
:func:`~pipeline.classify.tables.summarise`, :func:`pipeline.metrics.tables.compute_metrics` and
:func:`~pipeline.metrics.aggregate.aggregate_conditions`, and
:func:`pipeline.objective.anova.objective_anovas` -- and only what the option changes is
recomputed (:func:`plan`): a classification option needs no metrics, a metrics option no
classification, ``classify.dominant_tie`` only the driver summaries, ``metrics.day2_runs`` and
``metrics.aggregate`` only the aggregation of the default curve table. The per-run tables are
reused by content key (:mod:`pipeline.cache`): the default's from the classify and metrics
stages' outputs, each reading's from its own cache in ``data/cache/sensitivity/``, so a
re-run after adding a participant computes only that participant's runs.
"""

from __future__ import annotations

import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.sensitivity.config import parse_reading
from pipeline.sensitivity.headline import class_quantities, compare, condition_quantities

OUT_COLUMNS = ["quantity", "subset", "reading", "value", "default_value", "change", "change_pct"]
DEFAULT = "default"
#: Options that change only the driver summaries of the per-run classes.
SUMMARY_ONLY = {("classify", "dominant_tie")}
#: Options that change only the aggregation of the per-run metrics.
AGGREGATION_ONLY = {("metrics", "day2_runs"), ("metrics", "aggregate")}


@dataclass(frozen=True)
class Reading:
    text: str  # "section.key=value"
    section: str
    key: str
    value: Any

    @classmethod
    def parse(cls, text: str) -> "Reading":
        try:
            section, key, value = parse_reading(text)
        except ValueError as err:
            raise PipelineError(str(err), column="sensitivity.readings") from None
        return cls(text, section, key, value)

    @property
    def slug(self) -> str:
        return re.sub(r"[^A-Za-z0-9]+", "_", self.text).strip("_")


def plan(reading: Reading) -> set[str]:
    """What ``reading`` needs recomputed: of ``classify_runs``, ``class_summary``, ``metric_runs``, ``aggregate``.

    >>> sorted(plan(Reading.parse("segment.curve_start=arc_start")))
    ['aggregate', 'class_summary', 'classify_runs', 'metric_runs']
    >>> sorted(plan(Reading.parse("metrics.day2_runs=first")))
    ['aggregate']
    """
    where = (reading.section, reading.key)
    if reading.section == "segment":
        return {"classify_runs", "class_summary", "metric_runs", "aggregate"}
    if reading.section == "classify":
        return {"class_summary"} if where in SUMMARY_ONLY else {"classify_runs", "class_summary"}
    return {"aggregate"} if where in AGGREGATION_ONLY else {"metric_runs", "aggregate"}


@dataclass
class Setting:
    """The sections the analysis reads, under one reading."""

    classify: Any
    segment: Any
    metrics: Any

    def changed(self, reading: Reading) -> "Setting":
        section = getattr(self, reading.section)
        return Setting(**{**self.__dict__, reading.section: section.model_copy(update={reading.key: reading.value})})


class Analysis:
    """The analysis of one folder of canonical runs, under any :class:`Setting`."""

    def __init__(self, runs_dir: str | Path, params: Any, processed: str | Path, cache_dir: str | Path,
                 workers: int | None = None, reuse: bool = True) -> None:
        from pipeline.road.geometry import road_from_config
        from pipeline.schema import list_runs

        self.params = params
        self.files = list_runs(runs_dir)
        if not self.files:
            raise PipelineError("no canonical runs", file=runs_dir, hint="run `hsc ingest` first")
        self.road = road_from_config(params.road, params.ingest.frame)
        self.processed, self.cache_dir = Path(processed), Path(cache_dir)
        self.workers = params.sensitivity.workers if workers is None else workers
        self.reuse = reuse
        self.has_manual = params.design.sessions.manual is not None

    # -- per-run tables, reused by content key ---------------------------------------------------
    def curves(self, setting: Setting, cache: str | None) -> pd.DataFrame:
        """The classify stage's per-curve table (``cache``: this reading's file stem; None = the stage's own curves.csv)."""
        from pipeline.cache import read_previous
        from pipeline.classify.tables import classify_runs, read_curves
        from pipeline.io import write_parquet

        if cache is None:
            previous = read_previous(self.processed / "curves.csv", read_curves) if self.reuse else None
        else:
            path = self.cache_dir / f"{cache}_curves.parquet"
            previous = read_previous(path, pd.read_parquet) if self.reuse else None
        curves = classify_runs(self.files, setting.classify, setting.segment, self.road, self.params.road, previous,
                               factors=self.params.design.factors)
        if cache is not None:
            write_parquet(curves, path)
        return curves

    def curve_metrics(self, setting: Setting, cache: str | None) -> pd.DataFrame:
        """The metrics stage's curve table (``cache`` as :meth:`curves`)."""
        from pipeline.cache import read_previous
        from pipeline.io import write_parquet
        from pipeline.metrics.tables import compute_metrics

        if cache is None:
            paths = (self.processed / "curve_metrics.parquet", self.processed / "curve_conflict_definitions.parquet")
        else:
            paths = (self.cache_dir / f"{cache}_curve_metrics.parquet", self.cache_dir / f"{cache}_conflicts.parquet")
        previous = tuple(read_previous(p, pd.read_parquet) for p in paths) if self.reuse else None
        road_cfg = self.params.road
        table, conflicts = compute_metrics(self.files, setting.metrics, setting.segment, self.road, road_cfg.lane_width_m,
                                           road_cfg.car_width_m, setting.metrics.conflict_definition, self.workers,
                                           previous=previous)
        if cache is not None:
            write_parquet(table, paths[0])
            write_parquet(conflicts, paths[1])
        return table

    # -- headline quantities ---------------------------------------------------------------------
    def class_rows(self, curves: pd.DataFrame, setting: Setting) -> pd.DataFrame:
        from pipeline.classify.tables import summarise

        tables = summarise(curves, setting.classify.dominant_tie, setting.metrics.day2_runs, design=self.params.design)
        return class_quantities(tables["driver_classes"], tables["driver_labels"], list(self.params.sensitivity.labels))

    def condition_rows(self, table: pd.DataFrame, setting: Setting) -> pd.DataFrame:
        conditions = self.conditions(table, setting)
        if conditions is None:
            return pd.DataFrame(columns=["quantity", "subset", "value"])
        return condition_quantities(conditions, list(self.params.sensitivity.measures), self.params.stats, self.params.design)

    def conditions(self, table: pd.DataFrame, setting: Setting) -> pd.DataFrame | None:
        """condition_metrics as the metrics stage writes it (None without measured haptic curves)."""
        from pipeline.metrics.aggregate import aggregate_conditions

        factors = [f for f in self.params.design.factors if f in table]
        if table.empty or not factors or not (table[factors].notna().any(axis=1) & ~table["training"].astype(bool)).any():
            return None
        return aggregate_conditions(table, setting.metrics.aggregate, day2_runs=setting.metrics.day2_runs,
                                    factors=self.params.design.factors)


def default_setting(params: Any) -> Setting:
    return Setting(params.classify, params.segment, params.metrics)


def sensitivity_table(runs_dir: str | Path, params: Any, processed: str | Path = "data/processed",
                      cache_dir: str | Path | None = None, workers: int | None = None, reuse: bool = True,
                      log=None) -> pd.DataFrame:
    """The headline quantities under the defaults and under each of ``params.sensitivity.readings``.

    Returns the table of ``reports/tables/sensitivity.csv``: :data:`OUT_COLUMNS` and
    ``synthetic``; the default's rows have reading ``default`` and change 0. A reading has
    rows only for the quantities it can change (:func:`plan`): a classification reading the
    class quantities, a metrics reading the condition quantities, a segmentation reading both.
    """
    log = log or (lambda text: print(text, file=sys.stderr))
    from pipeline.cache import stage_cache

    cache_dir = stage_cache("sensitivity", cache_dir)
    analysis = Analysis(runs_dir, params, processed, cache_dir, workers, reuse)
    readings = [Reading.parse(t) for t in params.sensitivity.readings]
    base = default_setting(params)
    t0 = time.perf_counter()
    default_curves = analysis.curves(base, None) if analysis.has_manual else None
    default_table = analysis.curve_metrics(base, None)
    class_default = analysis.class_rows(default_curves, base) if analysis.has_manual else None
    condition_default = analysis.condition_rows(default_table, base)
    default_rows = pd.concat([r for r in (class_default, condition_default) if r is not None], ignore_index=True)
    parts = [compare(default_rows, default_rows, DEFAULT)]
    log(f"hsc sensitivity: default: {len(default_rows)} headline quantities in {time.perf_counter() - t0:.1f} s")
    if params.design.gain_factor is None and not condition_default.empty:
        from pipeline.sensitivity.headline import NO_GAIN_ROLE

        log(f"hsc sensitivity: {NO_GAIN_ROLE}")
    for reading in readings:
        t0 = time.perf_counter()
        todo = plan(reading)
        setting = base.changed(reading)
        rows = []
        if analysis.has_manual and "class_summary" in todo:
            curves = analysis.curves(setting, reading.slug) if "classify_runs" in todo else default_curves
            rows.append(compare(class_default, analysis.class_rows(curves, setting), reading.text))
        if "aggregate" in todo and not condition_default.empty:
            table = analysis.curve_metrics(setting, reading.slug) if "metric_runs" in todo else default_table
            rows.append(compare(condition_default, analysis.condition_rows(table, setting), reading.text))
        if rows:
            parts.extend(rows)
        log(f"hsc sensitivity: {reading.text}: recomputed {', '.join(sorted(todo))} in {time.perf_counter() - t0:.1f} s")
    _remove_stale_caches(cache_dir, {r.slug for r in readings})
    out = pd.concat(parts, ignore_index=True)[OUT_COLUMNS]
    synthetic = bool(default_table["synthetic"].astype(bool).any()) if "synthetic" in default_table else False
    return out.assign(synthetic=synthetic)


CACHE_SUFFIXES = ("_curves.parquet", "_curve_metrics.parquet", "_conflicts.parquet")


def _remove_stale_caches(cache_dir: Path, slugs: set[str]) -> None:
    """Delete the caches of readings no longer listed (they would only grow)."""
    if not cache_dir.is_dir():
        return
    for path in cache_dir.iterdir():
        suffix = next((s for s in CACHE_SUFFIXES if path.name.endswith(s)), None)
        if suffix and path.name[: -len(suffix)] not in slugs:
            path.unlink(missing_ok=True)


def largest_changes(table: pd.DataFrame, per_reading: int = 3, alpha: float = 0.05) -> pd.DataFrame:
    """Per reading, the ``per_reading`` rows with the largest relative change (the report's view).

    Rank: an ANOVA p whose significance at ``alpha`` flips first, then a change from a default
    of 0 (change_pct NaN), then |change_pct|; the relative change of a p-value (1e-18 to 1e-9
    is +1e11 %) says little, so other ``anova_p`` rows are left out (and the shown ones have no
    change_pct), and so are rows without change.
    """
    rows = table[(table["reading"] != DEFAULT) & (table["change"].abs() > 0)].copy()
    is_p = rows["quantity"] == "anova_p"
    flips = is_p & ((rows["value"] < alpha) != (rows["default_value"] < alpha))
    rows = rows[~is_p | flips]
    if rows.empty:
        return rows.reset_index(drop=True)
    rank = rows["change_pct"].abs().fillna(float("inf"))
    rows["_rank"] = rank.where(~flips[rows.index], float("inf"))
    rows["_flip"] = flips[rows.index].astype(int)
    rows = rows.sort_values(["_flip", "_rank"], ascending=[False, False], kind="stable")
    order = {r: i for i, r in enumerate(pd.unique(table["reading"]))}
    top = rows.groupby("reading", sort=False).head(per_reading)
    top = top.sort_values("reading", key=lambda s: s.map(order), kind="stable")
    top = top.drop(columns=["_rank", "_flip"]).reset_index(drop=True)
    top.loc[top["quantity"] == "anova_p", "change_pct"] = float("nan")  # not shown: see above
    return top
