"""The ``subjective`` stage: questionnaire CSV -> tables and figures (file I/O at this edge only)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.io import save_figure, write_csv
from pipeline.subjective import analysis, figures
from pipeline.subjective.questionnaire import read_questionnaires, score_van_der_laan

#: Output tables and figures, by key of the dict :func:`run_subjective` returns.
TABLES = {
    "kruskal": "subjective_kruskal.csv",
    "friedman": "subjective_friedman.csv",
    "descriptives": "subjective_descriptives.csv",
    "reliability": "subjective_reliability.csv",
    "scores": "subjective_scores.csv",
}
FIGURES = {"cars": "cars", "satisfaction_usefulness": "satisfaction_usefulness"}

_SCORE_COLUMNS = ["participant", "group", "manual_class", "hcr", "ff", "cars", "confidence",
                  "usefulness", "satisfaction"]


def analyse(scored: pd.DataFrame, cfg) -> dict[str, pd.DataFrame]:
    """All tables of the stage from the scored questionnaire table (pure)."""
    return {
        "kruskal": analysis.kruskal_between_groups(scored, cfg),
        "friedman": analysis.friedman_across_hcr(scored, cfg),
        "descriptives": analysis.descriptives(scored, cfg),
        "reliability": analysis.reliability(scored, cfg),
        "scores": scored[_SCORE_COLUMNS].astype({"group": str, "hcr": str, "cars": "Int64"}),
    }


def run_subjective(cfg, questionnaires_path: str | Path, tables_dir: str | Path, figures_dir: str | Path) -> dict[str, Path]:
    """Validate, score and analyse the questionnaires; write the tables and figures.

    Everything is read, validated, computed and drawn in memory before the first file is
    written, so invalid input (a :class:`~pipeline.errors.PipelineError`) leaves no output;
    each file is written atomically.

    Returns the written paths: keys of :data:`TABLES`, and ``<figure>_png`` / ``<figure>_pdf``
    for each of :data:`FIGURES`.
    """
    table = read_questionnaires(questionnaires_path, cfg)
    scored = score_van_der_laan(table, cfg)
    tables = analyse(scored, cfg)
    figs = {
        "cars": figures.cars_figure(scored, tables["descriptives"], cfg),
        "satisfaction_usefulness": figures.satisfaction_usefulness_figure(tables["descriptives"], scored, cfg),
    }
    written: dict[str, Path] = {}
    try:
        for key, name in TABLES.items():
            written[key] = write_csv(tables[key], Path(tables_dir) / name)
        for key, fig in list(figs.items()):
            png, pdf = save_figure(fig, Path(figures_dir) / FIGURES[key])
            figs.pop(key)
            written[f"{key}_png"], written[f"{key}_pdf"] = png, pdf
    finally:
        import matplotlib.pyplot as plt

        for fig in figs.values():
            plt.close(fig)
    return written
