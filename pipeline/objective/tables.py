"""File edge of the objective stage: condition table -> ANOVA tables, definition comparison, figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError

TABLES = {
    "anova": "objective_anova.csv",
    "normality": "objective_normality.csv",
    "thesis": "objective_anova_thesis.csv",
    "thesis_md": "objective_anova_thesis.md",
    "definitions": "conflict_definitions.csv",
    "pairwise": "objective_pairwise.csv",
    "emmeans": "objective_emmeans.csv",
    "descriptives": "objective_descriptives.csv",
    "gain_change": "objective_gain_change.csv",
    # the gain-change table under its former name and columns (ff_low, ff_high, mean_low,
    # mean_high), kept for one release so that scripts reading it keep working; then removed
    "ff_change": "objective_ff_change.csv",
}
#: Tables that need a role of ``design.roles``: key of :data:`TABLES` -> the role.
ROLE_TABLES = {"gain_change": "gain", "ff_change": "gain"}


def left_out(design: Any = None) -> dict[str, str]:
    """The stage's tables the design leaves out -> one line saying why (printed by ``hsc objective``;
    for the report to show).

    >>> from pipeline.experiment import DesignConfig
    >>> left_out(DesignConfig(within={"reference": ["a", "b"], "visibility": ["on", "off"]}, training=[]))
    {'objective_gain_change.csv': 'no gain-change table: design.roles.gain is null'}
    """
    from pipeline.objective.posthoc import NO_GAIN_ROLE
    from pipeline.objective.specs import _design

    design = _design(design)
    return {} if design.gain_factor is not None else {TABLES["gain_change"]: NO_GAIN_ROLE}


def read_conditions(path: str | Path) -> pd.DataFrame:
    path = Path(path)
    if not path.exists():
        raise PipelineError("condition table not found", file=path, hint="run `hsc metrics` first")
    return pd.read_csv(path, dtype={"participant": str})


def _is_synthetic(conditions: pd.DataFrame) -> bool:
    """Whether any row of the condition table comes from synthetic runs."""
    return bool(conditions.get("synthetic", pd.Series([False])).astype(bool).any())


def run_tables(conditions: pd.DataFrame, cfg: Any, stats_cfg: Any, tables_dir: str | Path, source: str,
               conflicts: pd.DataFrame | None = None, aggregate: str = "median", force: bool = False,
               design: Any = None) -> dict[str, Path]:
    """Write the ANOVA, normality, thesis-layout, post-hoc, descriptive, gain-change and conflict-definition tables.

    ``design`` (``params.design``) gives the within factors (in the order written) and roles;
    without the gain role (``design.roles.gain``) the gain-change table and its legacy copy
    ``objective_ff_change.csv`` are not written (:func:`left_out` says why). Returns the
    written files by key of :data:`TABLES`. The tables are kept, not recomputed, when they were written from the same data (the
    condition table and the measured day-2 conflict rows, by value), parameters and code
    (``tables_dir/.objective_tables.json``), or copied back from the stage's cache folder when
    deleted since (:class:`pipeline.cache.OutputStore`); ``force`` recomputes them.
    """
    from pipeline.cache import OutputRecord, OutputStore, stage_cache, value_key
    from pipeline.metrics.aggregate import measured_haptic_curves

    from pipeline.objective.specs import _design

    tables_dir = Path(tables_dir)
    roles = _design(design).roles
    names = [k for k in TABLES if (k != "definitions" or conflicts is not None)
             and (k not in ROLE_TABLES or getattr(roles, ROLE_TABLES[k]) is not None)]
    files = {k: tables_dir / TABLES[k] for k in names}
    # only the measured day-2 rows enter the comparison: other rows (a new day-1 driver) change nothing
    used_conflicts = measured_haptic_curves(conflicts) if conflicts is not None else None
    key = value_key("objective tables", conditions, used_conflicts, cfg, stats_cfg, source, aggregate, design)
    record = OutputRecord(tables_dir / ".objective_tables.json", force=force)
    # deleted with the stage's outputs (dvc repro) but made from the same data before: copied back
    store = OutputStore(stage_cache("objective") / "tables")
    names = tuple(TABLES[k] for k in files)
    if record.current("tables", key, list(files.values())):
        record.keep("tables", key, list(files.values()))
        record.close()
        if not store.has("tables", key, names):
            store.keep("tables", key, {f.name: f.read_bytes() for f in files.values()})
        return files
    if not force and store.restore("tables", key, names, list(files.values())):
        record.made("tables", key, list(files.values()))
        record.close()
        return files
    written = _write_tables(conditions, cfg, stats_cfg, tables_dir, source, conflicts, aggregate, design)
    # in the order of ``files``, as `current` compares them next time
    made = [written[k] for k in files if k in written]
    record.made("tables", key, made)
    record.close()
    if len(made) == len(files):
        store.keep("tables", key, {f.name: f.read_bytes() for f in made})
    return written


def _write_tables(conditions: pd.DataFrame, cfg: Any, stats_cfg: Any, tables_dir: Path, source: str,
                  conflicts: pd.DataFrame | None, aggregate: str, design: Any = None) -> dict[str, Path]:
    from pipeline.io import write_csv, write_text
    from pipeline.objective.anova import objective_anovas, thesis_markdown, thesis_table
    from pipeline.objective.definitions import compare_definitions

    anova, normality = objective_anovas(conditions, list(cfg.measures), stats_cfg.correction, stats_cfg.alpha, source,
                                        design=design)
    from pipeline.objective.posthoc import (LEGACY_COLUMNS, analysis_subsets, gain_change, objective_descriptives,
                                            objective_posthoc, pairwise_specs)
    from pipeline.objective.specs import _design

    thesis = thesis_table(anova)
    measures = list(cfg.measures)
    # the subsets of the analyses once for the three tables (each checked for balance)
    analyses = analysis_subsets(conditions, measures, design)
    pairwise, emmeans = objective_posthoc(conditions, measures, pairwise_specs(cfg, design), cfg.padjust, design, analyses)
    descriptives = objective_descriptives(conditions, measures, design, analyses)
    change = gain_change(conditions, measures, design, analyses) if _design(design).gain_factor is not None else None
    synthetic = _is_synthetic(conditions)
    # a table copied out of the report must still say where its numbers come from
    written = {
        "anova": write_csv(anova.assign(synthetic=synthetic), tables_dir / TABLES["anova"]),
        "normality": write_csv(normality.assign(synthetic=synthetic), tables_dir / TABLES["normality"]),
        "thesis": write_csv(thesis.assign(synthetic=synthetic), tables_dir / TABLES["thesis"]),
        "thesis_md": write_text(thesis_markdown(thesis, synthetic, design), tables_dir / TABLES["thesis_md"]),
        "pairwise": write_csv(pairwise.assign(synthetic=synthetic), tables_dir / TABLES["pairwise"]),
        "emmeans": write_csv(emmeans.assign(synthetic=synthetic), tables_dir / TABLES["emmeans"]),
        "descriptives": write_csv(descriptives.assign(synthetic=synthetic), tables_dir / TABLES["descriptives"]),
    }
    if change is not None:
        written["gain_change"] = write_csv(change.assign(synthetic=synthetic), tables_dir / TABLES["gain_change"])
        written["ff_change"] = write_csv(change.rename(columns=LEGACY_COLUMNS).assign(synthetic=synthetic),
                                         tables_dir / TABLES["ff_change"])
    if conflicts is not None:
        factors = list(_design(design).factors)
        written["definitions"] = write_csv(compare_definitions(conflicts, aggregate, factors=factors).assign(synthetic=synthetic),
                                           tables_dir / TABLES["definitions"])
    return written


def _participant_runs(runs_dir: Path, participant: str, design: Any = None) -> list[tuple[Any, Path]]:
    """(meta, path) of the participant's measured day-2 runs, the first trial of each condition,
    in the design's level order (the first factor slowest, each factor's levels as declared)."""
    from pipeline.objective.specs import _design
    from pipeline.schema import list_runs, read_run_meta

    design = _design(design)
    factors = list(design.factors)

    chosen: dict[tuple, tuple[Any, Path]] = {}
    for path in list_runs(runs_dir):
        meta = read_run_meta(path)
        if meta.participant != participant or not meta.haptic or meta.training:
            continue
        key = tuple(meta.level(f) for f in factors)
        if key not in chosen or meta.trial < chosen[key][0].trial:
            chosen[key] = (meta, path)

    def rank(factor, value):
        from pipeline.experiment import same_level

        levels = list(design.within[factor])
        return next((i for i, lv in enumerate(levels) if same_level(lv, value)), len(levels))

    def order(key):
        return tuple((rank(f, v), str(v)) for f, v in zip(factors, key))

    return [chosen[k] for k in sorted(chosen, key=order)]


def run_figures(conditions: pd.DataFrame, cfg: Any, figures_dir: str | Path, *, runs_dir: str | Path | None = None,
                labels_path: str | Path | None = None, metrics_cfg: Any = None, segment_cfg: Any = None,
                road: Any = None, force: bool = False, design: Any = None, figures_cfg: Any = None,
                pairwise: pd.DataFrame | None = None) -> list[Path]:
    """Interaction plot per measure; per-driver time series and trajectories; conflict per sub-group.

    ``design`` (``params.design``) orders groups and levels; ``figures_cfg`` (``params.figures``)
    gives formats, widths and the journal mode; ``pairwise`` (columns ``spec, by, level_a,
    level_b, p_adj``; see :func:`pipeline.objective.figures.interaction`) adds significance
    marks. File stems end in ``_synthetic`` for synthetic data. A figure whose data are
    unchanged since it was written is kept (``force`` redraws it); the others are drawn in
    parallel (:func:`pipeline.figures.render.render_figures`).
    """
    from pipeline.figures.render import FigureJob, render_figures
    from pipeline.figures.style import figure_stem
    from pipeline.objective import figures

    figures_dir = Path(figures_dir)
    synthetic = _is_synthetic(conditions)
    # each figure gets only its measure's comparisons: the others change nothing in it
    jobs = [FigureJob(figure_stem(f"overview_{measure}", synthetic), figures.interaction,
                      (conditions, measure, design, figures_cfg, figures.pairwise_rows(pairwise, measure), synthetic))
            for measure in cfg.measures]

    if labels_path is not None and Path(labels_path).exists():
        labels = pd.read_csv(labels_path, dtype={"participant": str})
        # the figure joins the labels to the conditions: the labels of other drivers change nothing in it
        labels = labels[labels["participant"].astype(str).isin(conditions["participant"].astype(str))]
        jobs.append(FigureJob(figure_stem("conflict_subgroups", synthetic), figures.conflict_subgroups,
                              (conditions, labels, list(cfg.subgroups), synthetic, figures_cfg, design)))

    if runs_dir is not None and Path(runs_dir).is_dir():
        participant = cfg.figure_participant or sorted(conditions["participant"].astype(str).unique())[0]
        chosen = _participant_runs(Path(runs_dir), participant, design)
        if not chosen:
            raise PipelineError(f"participant {participant} has no measured day-2 run", file=runs_dir,
                                column="objective.figure_participant",
                                hint="set objective.figure_participant to a participant of the haptic session")
        paths = [path for _, path in chosen]
        driver_synthetic = synthetic or any(meta.synthetic for meta, _ in chosen)
        args = (paths, participant, metrics_cfg, segment_cfg, road, driver_synthetic, figures_cfg, design)
        jobs.append(FigureJob(figure_stem(f"timeseries_p{participant}", driver_synthetic), driver_timeseries, args))
        jobs.append(FigureJob(figure_stem(f"trajectories_p{participant}", driver_synthetic), driver_trajectories, args))
    return render_figures(jobs, figures_dir, "objective", force=force, cfg=figures_cfg)


def _driver_runs(paths: list[Path], metrics_cfg: Any, segment_cfg: Any, road: Any) -> tuple[list, pd.DataFrame]:
    """Per run: (condition, run, conflict indicator); and the curve-window samples of all runs
    (a column per within factor of the run's condition, as its metadata names them)."""
    from pipeline.metrics.phase_metrics import conflict_indicator
    from pipeline.metrics.layout import curve_windows
    from pipeline.schema import read_run
    from pipeline.segment import segment_run

    series, profiles = [], []
    for path in paths:
        df, meta = read_run(path)
        segments = segment_run(df, segment_cfg, road)
        series.append((dict(meta.condition), df, conflict_indicator(df, segments, metrics_cfg)))
        windows = curve_windows(segments, len(df))
        valid = windows.prep | windows.curve
        t = df["t"].to_numpy()
        t_rel = t[windows.index] - t[windows.curve_start][:, None]
        rows = np.nonzero(valid)[0]
        profiles.append(pd.DataFrame({
            **meta.condition, "run_id": meta.run_id,
            "curve": segments["curve"].to_numpy()[rows], "direction": segments["direction"].to_numpy()[rows],
            "t_rel_s": t_rel[valid], "lateral": df["lateral"].to_numpy()[windows.index[valid]],
        }))
    return series, pd.concat(profiles, ignore_index=True)


def driver_timeseries(paths: list[Path], participant: str, metrics_cfg: Any, segment_cfg: Any, road: Any,
                      synthetic: bool, figures_cfg: Any = None, design: Any = None):
    """:func:`pipeline.objective.figures.timeseries` of one driver's runs (files, in display order)."""
    from pipeline.objective import figures

    series, _ = _driver_runs(paths, metrics_cfg, segment_cfg, road)
    return figures.timeseries(series, participant, synthetic, figures_cfg, design)


def driver_trajectories(paths: list[Path], participant: str, metrics_cfg: Any, segment_cfg: Any, road: Any,
                        synthetic: bool, figures_cfg: Any = None, design: Any = None):
    """:func:`pipeline.objective.figures.trajectories` of one driver's runs (files, in display order)."""
    from pipeline.objective import figures

    _, profiles = _driver_runs(paths, metrics_cfg, segment_cfg, road)
    return figures.trajectories(profiles, participant, synthetic, figures_cfg, design)
