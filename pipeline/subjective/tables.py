"""The ``subjective`` stage: questionnaire CSV -> tables and figures (file I/O at this edge only)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.io import write_csv
from pipeline.subjective import analysis, figures, sources
from pipeline.experiment import level_text
from pipeline.subjective.config import friedman_across
from pipeline.subjective.questionnaire import score_van_der_laan

#: Output tables and figures, by key of the dict :func:`run_subjective` returns.
TABLES = {
    "kruskal": "subjective_kruskal.csv",
    "friedman": "subjective_friedman.csv",
    "descriptives": "subjective_descriptives.csv",
    "reliability": "subjective_reliability.csv",
    "scores": "subjective_scores.csv",
    "wilcoxon": "subjective_wilcoxon.csv",
    "dunn": "subjective_dunn.csv",  # only with more than two groups
}
FIGURES = {"cars": "cars", "satisfaction_usefulness": "satisfaction_usefulness"}

_SCORE_ID_COLUMNS = ["participant", "group", "manual_class"]
_SCORE_ANSWER_COLUMNS = ["cars", "confidence", "usefulness", "satisfaction"]


def analyse(scored: pd.DataFrame, cfg, design) -> dict[str, pd.DataFrame]:
    """All tables of the stage from the scored questionnaire table (pure)."""
    ids = [c for c in _SCORE_ID_COLUMNS if c in scored.columns]
    return {
        "kruskal": analysis.kruskal_between_groups(scored, cfg, design),
        "friedman": analysis.friedman_within(scored, cfg, design),
        "descriptives": analysis.descriptives(scored, cfg, design),
        "reliability": analysis.reliability(scored, cfg, design),
        "scores": scored[[*ids, *design.factors, *_SCORE_ANSWER_COLUMNS]].astype({"group": str, "cars": "Int64"}),
        "wilcoxon": analysis.pairwise_wilcoxon_within(scored, cfg, design),
        **({"dunn": analysis.dunn_between_groups(scored, design)} if len(design.groups) > 2 else {}),
    }


def _as_written(table: pd.DataFrame, design) -> pd.DataFrame:
    """Levels as the design writes them (a gain 1.0 declared as 1 is written 1, not 1.0)."""
    columns = [f for f in [*design.factors, "level_a", "level_b"] if f in table.columns]
    return table.assign(**{f: table[f].map(level_text) for f in columns})


def run_subjective(
    cfg,
    design,
    questionnaires_path: str | Path,
    tables_dir: str | Path,
    figures_dir: str | Path,
    participants: str | Path | None = None,
    figures_cfg=None,
    added_dir: str | Path | None = None,
) -> dict[str, Path]:
    """Validate, score and analyse the questionnaires against the design; write tables and figures.

    Parameters
    ----------
    cfg : the ``subjective`` section (items, quartile method, significance marks, jitter).
    design : the ``design`` section (groups, within factors and levels, in table order).
    questionnaires_path : the questionnaire CSV.
    tables_dir, figures_dir : output folders.
    participants : participants.csv (normally the one beside the manifest), or None. When
        given, the participants per group are counted from it (a group with fewer answers is
        labelled incomplete) and every questionnaire participant must be in it, in the same
        group; when None they are counted from the questionnaire file.
    figures_cfg : the ``figures`` section (formats, widths, journal mode; default its defaults).
    added_dir : the folder of the participants added with ``hsc add-participant``
        (``data/raw/added``), or None. Their participants.csv count in the groups (one without
        answers is a non-respondent, printed) and their questionnaires.csv are analysed with
        the experiment's answers; all through :mod:`pipeline.subjective.sources`.

    Everything is read, validated and computed before the first file is written, so invalid
    input (a :class:`~pipeline.errors.PipelineError`) leaves no output; each file is written
    atomically. The figures are drawn by :func:`pipeline.figures.render.render_figures`: one
    whose data are unchanged is kept.

    Returns the written paths: keys of :data:`TABLES`, and ``<figure>_<format>`` (e.g.
    ``cars_png``) for each of :data:`FIGURES` and each of ``figures_cfg.formats``.
    """
    from pipeline.figures.render import FORMATS, FigureJob, render_figures

    friedman_across(cfg, design)  # an undeclared factor fails before any file is read
    everyone = sources.read_all_participants(participants, added_dir)
    groups_of = sources.participant_groups(everyone, design) if len(everyone) else None
    # without the main participants.csv (the demo), its questionnaire participants are not checked
    table = sources.read_all_questionnaires(questionnaires_path, design, added_dir,
                                            groups_of if participants is not None else None)
    expected = sources.expected_per_group(table, groups_of, design)
    for rec in sources.respondents(table, groups_of, design).to_dict("records"):
        if rec["non_respondents"]:
            print(f"subjective: group {rec['group']}: {rec['participants'] - rec['respondents']} of {rec['participants']} "
                  f"participant(s) without answers (non-respondents): {rec['non_respondents'].replace(';', ', ')}")
    scored = score_van_der_laan(table, cfg)
    tables = analyse(scored, cfg, design)
    written: dict[str, Path] = {}
    for key, name in TABLES.items():
        if key in tables:
            written[key] = write_csv(_as_written(tables[key], design), Path(tables_dir) / name)
    jobs = [
        FigureJob(FIGURES["cars"], figures.cars_figure, (scored, tables["descriptives"], cfg, design, expected, figures_cfg)),
        FigureJob(FIGURES["satisfaction_usefulness"], figures.satisfaction_usefulness_figure,
                  (tables["descriptives"], scored, cfg, design, expected, figures_cfg)),
    ]
    render_figures(jobs, figures_dir, "subjective", cfg=figures_cfg)
    formats = tuple(figures_cfg.formats) if figures_cfg is not None else FORMATS
    for key, stem in FIGURES.items():
        for fmt in formats:
            written[f"{key}_{fmt}"] = Path(figures_dir) / f"{stem}.{fmt}"
    return written
