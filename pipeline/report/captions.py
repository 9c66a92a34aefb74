"""Captions of the report's tables and figures, keyed by file stem, and the section each belongs to.

A caption is written for a reader of the paper: what is shown, of whom, and how to read it. A
file without an entry gets a generic caption from its name, so a new table or figure is never
dropped from the report. Captions of outputs made from synthetic logs are prefixed with
``SYNTHETIC DATA.`` by the report, not here.

Captions name the experiment's own factors (``params.design``): a factor is called "reference
trajectory" or "feedforward gain" only when ``design.roles`` gives it that role, else by its
name, so a lab's report never describes its factors in the thesis's words. Nothing here cites
the thesis: a project's template may replace any caption (``caption_overrides``, see the demo's
``report_template.html.j2``).
"""

from __future__ import annotations

import re

#: Report sections in the order of a paper: (id, title).
SECTIONS = [
    ("provenance", "Data and provenance"),
    ("methods", "Methods"),
    ("sample", "Sample"),
    ("manual", "Manual driving: classification and reference trajectories"),
    ("subjective", "Subjective acceptance"),
    ("objective", "Objective acceptance: torques and conflict"),
    ("hypotheses", "Hypotheses"),
    ("sensitivity", "Sensitivity to analysis choices"),
    ("simulation", "Offline simulation"),
    ("other", "Other tables and figures"),
    ("parameters", "Parameters"),
]

#: (section, stem prefixes or figure sub-folders) in the order they are tried; first match wins.
SECTION_RULES = [
    ("manual", ("classification", "reclassification", "consistency", "hcr", "classify/", "hcr/", "intended")),
    ("subjective", ("subjective", "cars", "satisfaction_usefulness", "subjective/")),
    ("sensitivity", ("sensitivity",)),
    ("simulation", ("simulation", "sim_", "simulation/")),
    ("objective", ("objective", "conflict", "overview_", "timeseries", "trajectories", "objective/")),
]

#: Table captions, in the order the tables appear within their section.
TABLE_CAPTIONS = {
    "classification_table_xv": "Consistency of the day-1 class on day 2: per day-1 label and curve direction, the share of day-2 curves driven in the driver's own day-1 class, pooled over conditions and per condition.",
    "reclassification_shares": "Reclassification by guidance: the share of drivers of each day-1 label whose dominant day-2 class is each target class, per condition.",
    "hcr_optimality": "Optimality of the reference trajectories per curve direction: minimum time-to-lane-crossing (higher is safer) and maximum lateral acceleration (lower is more comfortable).",
    "subjective_descriptives": "Questionnaire scores per group and condition: n, median, quartiles, IQR and mean (CARS 1-10; Van der Laan usefulness and satisfaction -2..2).",
    "subjective_kruskal": "Kruskal-Wallis tests between the driver groups, per questionnaire measure and condition.",
    "subjective_dunn": "Dunn's pairwise comparisons between groups after Kruskal-Wallis (tie-corrected, Holm-adjusted).",
    "subjective_friedman": "Friedman tests across the levels of a within factor, per measure, group and level of the other factors (Kendall's W as effect size).",
    "subjective_wilcoxon": "Pairwise Wilcoxon signed-rank tests between the levels of the Friedman factor after Friedman (Holm-adjusted).",
    "subjective_reliability": "Internal consistency (Cronbach's alpha with 95 % CI) of the Van der Laan scales per condition.",
    "subjective_scores": "Scored questionnaires: one row per participant and condition (CARS, usefulness, satisfaction).",
    "objective_anova": "Mixed ANOVAs of the objective measures (within: the design's within factors; between: driver group; Type III). Each cell: F with the df quoted (Greenhouse-Geisser corrected where Mauchly's test rejected sphericity), p and partial eta squared; bold where p < alpha.",
    "objective_pairwise": "Pairwise comparisons of estimated marginal means (estimate = level a - level b, Holm-adjusted p within each family).",
    "objective_emmeans": "Estimated marginal means with 95 % confidence intervals.",
    "objective_descriptives": "Objective measures per group and condition: n, mean, SD, median and IQR.",
    "objective_gain_change": "Change of each measure from the first declared feedforward gain to each other gain (100 (other - first) / first, averaged over the other factors' levels), per group and over groups.",
    "objective_ff_change": "The gain-change table under its previous name (objective_ff_change.csv): change of each measure from the first declared feedforward gain to each other gain, per group and over groups.",
    "objective_anova_thesis": "The ANOVAs in a compact layout: df, F and significance marks per effect.",
    "objective_normality": "Normality of every ANOVA cell (Kolmogorov-Smirnov and Shapiro-Wilk).",
    "conflict_definitions": "Conflict time and torque per condition under each conflict definition (metrics.conflict_definition), and their rank agreement (Spearman) with the default definition.",
    "sensitivity": "Headline quantities recomputed under each alternative reading of the analysis, one choice at a time (sensitivity.readings, docs/sensitivity.md): day-1 label shares and counts, class shares and consistency; per measure the mean per condition, the gain change and the F and p of the ANOVA main effects. change = value - default_value, change_pct = 100 change / |default_value|; a reading has rows only for the quantities it can change.",
    "simulation_conflicts": "Offline simulation: conflict and torques for every driver tuning x reference tuning x feedforward gain.",
}

#: Figure captions, in the order the figures appear within their section.
FIGURE_CAPTIONS = {
    "classification_heatmap": "Dominant day-1 class of every driver, right-curve class (rows) x left-curve class (columns), with counts.",
    "consistency": "Consistency of manual driving: the share of a driver's curves driven in their dominant class, per curve direction.",
    "hcr_traces": "Reference trajectories (HCR): personalised and class-average lateral offset along the curve, per direction.",
    "cars": "CARS rating per condition (points: participants; bars: group medians). Higher is better (1-10).",
    "satisfaction_usefulness": "Van der Laan usefulness against satisfaction: median and IQR per condition, one panel per group.",
    "simulation_grid": "Offline simulation (driver model, not participants): conflict time and torque for every driver tuning x reference tuning, per feedforward gain.",
    "simulation_scenarios": "Offline simulation (driver model, not participants): lateral position and torques of every driver tuning x reference tuning, one 3 x 3 block per feedforward gain; shaded: conflict.",
    "sensitivity": "Sensitivity to the analysis choices: per alternative reading (columns, one option changed) and headline quantity (rows), the largest relative change over the quantity's subsets (colour, capped at 100 %; text: that change, 'from 0' when the default was 0); for ANOVA p the number of effects whose significance at alpha flips. Grey '-': the reading cannot change that quantity and it was not recomputed.",
    "conflict_subgroups": "Conflict time per condition for the driver labels compared in the sub-group analysis.",
}

_FIGURE_PATTERNS = [
    (re.compile(r"^reclassification_(?P<hcr>.+)$"),
     "Reclassification under the {hcr} reference: day-1 class (rows) x day-2 class (columns) of the drivers, per group."),
    (re.compile(r"^overview_(?P<measure>.+)$"),
     "{measure} per condition and group: mean with 95 % within-subject confidence interval (Cousineau-Morey); points: participants."),
    (re.compile(r"^timeseries_p(?P<p>.+)$"),
     "Torques of participant {p} over the road: driver, controller and their conflict, per condition."),
    (re.compile(r"^trajectories_p(?P<p>.+)$"),
     "Lateral position of participant {p} in every curve, per condition."),
    (re.compile(r"^sim_(?P<driver>.+)__hcr_(?P<hcr>.+)__k(?P<k>[0-9p]+)$"),
     "Offline simulation: the {driver} driver model guided by the reference of the {hcr} tuning, K_LoHS = {k}."),
]

MEASURE_NAMES = {
    "driver_torque_nm": "Driver torque [Nm]",
    "conflict_time_pct": "Conflict time [%]",
    "conflict_torque_nm": "Conflict torque [Nm]",
    "feedback_torque_nm": "Feedback torque [Nm]",
    "hsc_torque_nm": "Controller torque [Nm]",
    "feedforward_torque_nm": "Feedforward torque [Nm]",
}


def section_of(key: str) -> str:
    """Section of a table stem or of a figure's path relative to reports/figures (no suffix)."""
    for section, prefixes in SECTION_RULES:
        for prefix in prefixes:
            if prefix.endswith("/") and key.startswith(prefix):
                return section
        stem = key.rsplit("/", 1)[-1]
        if any(not p.endswith("/") and stem.startswith(p) for p in prefixes):
            return section
    return "other"


#: What a role calls its factor in a caption (singular, plural); a factor without a role is called by its name.
ROLE_WORDS = {"reference": ("reference trajectory", "reference trajectories"), "gain": ("feedforward gain", "feedforward gains")}


def factor_words(factor: str, design=None, plural: bool = False) -> str:
    """How a caption names a within factor: by its role when ``design.roles`` gives it one, else by its name.

    Parameters
    ----------
    factor : str
        A factor of ``design.within``.
    design : DesignConfig, optional
        The experiment's design; without it the factor is named as written.
    plural : bool
        The role's plural ("reference trajectories"); a factor without a role is then "the levels of <factor>".

    Returns
    -------
    str
        E.g. ``"feedforward gain"`` for the demo's ``ff``; ``"visibility"`` (or ``"the levels of visibility"``).
    """
    roles = getattr(design, "roles", None)
    for role, words in ROLE_WORDS.items():
        if roles is not None and getattr(roles, role, None) == factor:
            return ("the " + words[1]) if plural else words[0]
    name = factor.replace("_", " ")
    return f"the levels of {name}" if plural else name


def _and(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def _role_factors(design) -> set[str]:
    return {f for f in (design.reference_factor, design.gain_factor) if f is not None}


def _design_captions(design, friedman_across: str | None) -> dict[str, str]:
    """The captions that name factors, for ``design`` (Friedman factor ``friedman_across``)."""
    factors = list(design.factors)
    out = {}
    conditions = _and([factor_words(f, design) for f in factors])
    out["reclassification_shares"] = ("Reclassification by guidance: the share of drivers of each day-1 label whose dominant "
                                      f"day-2 class is each target class, per {conditions}")
    gain = design.gain_factor
    out["reclassification_shares"] += ", and pooled over the gains." if gain is not None and len(factors) > 1 else "."
    if friedman_across in factors:
        others = [f for f in factors if f != friedman_across]
        per = _and(["measure", "group", *(factor_words(f, design) for f in others)])
        out["subjective_friedman"] = (f"Friedman tests across {factor_words(friedman_across, design, plural=True)}, per {per} "
                                      "(Kendall's W as effect size).")
        between = factor_words(friedman_across, design, plural=True)
        between = between.removeprefix("the ") if friedman_across in _role_factors(design) else between
        out["subjective_wilcoxon"] = (f"Pairwise Wilcoxon signed-rank tests between the levels of each within factor (Holm-adjusted); "
                                      f"the rows with friedman_followup = True, between {between}, are the follow-ups of the Friedman tests.")
    if gain is not None:
        others = [f for f in factors if f != gain]
        roles = _role_factors(design)
        over = _and([factor_words(f, design, plural=True).removeprefix("the ") if f in roles else factor_words(f, design)
                     for f in others])
        over = f", averaged over {over}" if others else ""
        out["objective_gain_change"] = (f"Change of each measure from the first declared feedforward gain ({design.level_names(gain)[0]}) "
                                        f"to each other gain (100 (other - first) / first{over}), per group and over groups.")
    if design.reference_factor is not None:
        out["trajectories_p"] = "Lateral position of participant {p} in every curve, per condition, with the reference trajectory."
    return out


def _humanise(stem: str) -> str:
    return stem.replace("__", ", ").replace("_", " ")


def table_caption(stem: str, design=None, friedman_across: str | None = None) -> str:
    """Caption of reports/tables/<stem>.csv (a generic one when it has no entry).

    Parameters
    ----------
    stem : str
        The table's file stem.
    design : DesignConfig, optional
        The experiment's design: captions that name factors name its factors (by role where
        ``design.roles`` gives one). Without it, the captions that need factors are generic.
    friedman_across : str, optional
        The factor the Friedman tests ran across (the ``across`` column of subjective_friedman.csv).

    Returns
    -------
    str
    """
    if design is not None:
        named = _design_captions(design, friedman_across)
        if stem in named:
            return named[stem]
    return TABLE_CAPTIONS.get(stem, f"Table {_humanise(stem)} (see the CSV for its columns).")


def figure_caption(stem: str, design=None) -> str:
    """Caption of a figure file stem (a generic one when it has no entry); a `_synthetic` suffix is not part of the key.

    Parameters
    ----------
    stem : str
        The figure's file stem.
    design : DesignConfig, optional
        As for :func:`table_caption`.

    Returns
    -------
    str
    """
    from pipeline.figures.style import base_stem

    stem = base_stem(stem)
    if stem in FIGURE_CAPTIONS:
        return FIGURE_CAPTIONS[stem]
    named = _design_captions(design, None) if design is not None else {}
    for pattern, text in _FIGURE_PATTERNS:
        m = pattern.match(stem)
        if m:
            text = named.get(pattern.pattern[1:].split("(")[0], text)
            values = {k: (MEASURE_NAMES.get(v, v.replace("_", " ")) if k == "measure" else
                          v.replace("p", ".") if k == "k" else v.replace("_", " "))
                      for k, v in m.groupdict().items()}
            return text.format(**values)
    return f"Figure {_humanise(stem)}."


def order_key(stem: str, registry: dict) -> tuple:
    """Registry entries first, in registry order; then the rest alphabetically."""
    keys = list(registry)
    return (keys.index(stem), "") if stem in registry else (len(keys), stem)
