"""Statistics of the subjective measures (METHOD.md section 8): pure functions on the scored table.

The scored table is the output of :func:`~pipeline.subjective.questionnaire.score_van_der_laan`
(one row per participant and condition; NaN = unknown). Every test uses the values that are
available and reports its n: missing answers are excluded, never filled in.

The layout comes from the design (``design`` section of params.yaml): the groups
(``design.groups``, in order) and the within factors (``design.within``, first factor
slowest). Tables have one column per within factor, named after it, holding the declared
levels.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from pipeline.stats.nonparametric import correct_family, friedman, kruskal_wallis, significance_mark
from pipeline.stats.reliability import cronbach_alpha
from pipeline.subjective.questionnaire import ALL_GROUPS, conditions

#: The measures analysed, in table order.
MEASURES = ("cars", "satisfaction", "usefulness")
#: Columns of the reliability table taken from :func:`~pipeline.stats.reliability.cronbach_alpha`.
_RELIABILITY_COLUMNS = ("alpha", "n", "n_excluded", "k", "ci_low", "ci_high", "note")
#: Friedman's statistic needs this many levels of the within factor (scipy and the chi-squared approximation).
_FRIEDMAN_MIN_LEVELS = 3


def condition_rows(scored: pd.DataFrame, design, condition: tuple) -> pd.DataFrame:
    """The rows of one condition (a tuple of declared levels, one per factor)."""
    mask = np.ones(len(scored), dtype=bool)
    for factor, level in zip(design.factors, condition):
        mask &= (scored[factor] == level).to_numpy()
    return scored[mask]


def group_rows(scored: pd.DataFrame, group: str) -> pd.DataFrame:
    """The rows of one group, or all rows for :data:`ALL_GROUPS`."""
    return scored if group == ALL_GROUPS else scored[scored["group"] == group]


def table_groups(design, all_first: bool = False) -> list[str]:
    """The groups of the per-group tables: each design group and 'all' (only 'all' with one group)."""
    if len(design.groups) == 1:
        return [ALL_GROUPS]
    return [ALL_GROUPS, *design.groups] if all_first else [*design.groups, ALL_GROUPS]


def _levels(design, condition: tuple) -> dict:
    return dict(zip(design.factors, condition))


def descriptives(scored: pd.DataFrame, cfg, design) -> pd.DataFrame:
    """Median, quartiles, IQR and mean per measure, group and condition, on available values.

    Groups are ``design.groups`` and ``'all'`` (every participant; the only group when the
    design has one). Quartiles use :py:func:`numpy.quantile` with ``cfg.quantile_method``
    (default ``'linear'``, R's type 7).

    Columns ``measure, group, <factors>, n, median, q1, q3, iqr, mean, n_missing``
    (``n`` values available, ``n_missing`` unknown; all statistics NaN when n = 0).
    """
    rows = []
    for measure in MEASURES:
        for group in table_groups(design):
            in_group = group_rows(scored, group)
            for condition in conditions(design):
                values = condition_rows(in_group, design, condition)[measure]
                available = values.dropna().to_numpy(dtype=float)
                stats = dict.fromkeys(("median", "q1", "q3", "iqr", "mean"), np.nan)
                if available.size:
                    q1, median, q3 = np.quantile(available, [0.25, 0.5, 0.75], method=cfg.quantile_method)
                    stats = {"median": median, "q1": q1, "q3": q3, "iqr": q3 - q1, "mean": available.mean()}
                rows.append({
                    "measure": measure, "group": group, **_levels(design, condition), "n": int(available.size),
                    **stats, "n_missing": int(values.size - available.size),
                })
    return pd.DataFrame(rows)


def reliability(scored: pd.DataFrame, cfg, design) -> pd.DataFrame:
    """Cronbach's alpha per Van der Laan scale and condition, all participants, complete item sets.

    Columns ``scale, <factors>, alpha, n, n_excluded, k, ci_low, ci_high, note``.
    """
    rows = []
    for scale, items in (("usefulness", cfg.usefulness_items), ("satisfaction", cfg.satisfaction_items)):
        for condition in conditions(design):
            res = cronbach_alpha(condition_rows(scored, design, condition)[list(items)])
            rows.append({"scale": scale, **_levels(design, condition), **{c: res[c] for c in _RELIABILITY_COLUMNS}})
    return pd.DataFrame(rows)


def kruskal_between_groups(scored: pd.DataFrame, cfg, design) -> pd.DataFrame:
    """Kruskal-Wallis between the design's groups, per measure and condition.

    H (tie-corrected, Kruskal & Wallis 1952, via :func:`~pipeline.stats.nonparametric.kruskal_wallis`)
    over the G groups of ``design.groups``, chi-squared p with df = G - 1, on the values
    available in the cell. With one group there is nothing to compare: every row has H and p
    NaN, df 0 and a note saying so (the table keeps its shape for the report).

    ``p_holm``: p Holm-adjusted over the family of every test of the table (all measures and
    conditions; the 24 tests of the thesis's Tables VIII-X), NaN where H is.

    Columns ``measure, <factors>, H, df, p, sig, n_<group> ..., note, p_holm``, one ``n_<group>``
    per design group, named by the group.
    """
    rows = []
    single = len(design.groups) == 1
    for measure in MEASURES:
        for condition in conditions(design):
            cell = condition_rows(scored, design, condition)
            counts = {f"n_{g}": int(cell.loc[cell["group"] == g, measure].notna().sum()) for g in design.groups}
            if single:
                res = {"H": np.nan, "df": 0, "p": np.nan,
                       "note": f"one group ({design.groups[0]}) in the design: no between-group test"}
            else:
                res = kruskal_wallis(cell, dv=measure, between="group").iloc[0]
            rows.append({
                "measure": measure, **_levels(design, condition), "H": res["H"], "df": int(res["df"]), "p": res["p"],
                "sig": significance_mark(res["p"], cfg.significance_strong, cfg.significance_weak),
                **counts, "note": res["note"],
            })
    # one family: every measure x condition of the table (the 24 tests of the thesis's Tables VIII-X)
    return correct_family(pd.DataFrame(rows), p="p", method="holm", out="p_holm")


def friedman_within(scored: pd.DataFrame, cfg, design) -> pd.DataFrame:
    """Friedman across the levels of one within factor, at each level of the other factors.

    The factor is :func:`~pipeline.subjective.config.friedman_across` (``subjective.friedman_across``,
    else ``design.roles.reference``, else the first factor of ``design.within``), so the order
    in which params.yaml happens to list the factors does not choose it. For all participants
    together and per group (only 'all' with one group). Participants without a value at every
    level of that factor (for that measure and combination of the other factors) are excluded
    and counted in ``n_excluded``. The statistic is
    :func:`~pipeline.stats.nonparametric.friedman` (Friedman 1937, tie-corrected, with Kendall's
    W); with fewer than 3 levels it is not computed (NaN and a note).

    Parameters
    ----------
    scored : the scored questionnaire table.
    cfg : the ``subjective`` section.
    design : the ``design`` section.

    Returns
    -------
    DataFrame
        Columns ``measure, group, <other factors in design order>, chi2, df, p, kendall_w, n,
        n_excluded, sig, note, across, across_reason``: ``across`` is the factor tested,
        ``across_reason`` why it is that one (``option``, ``role`` or ``first_factor``, see
        :data:`~pipeline.subjective.config.ACROSS_REASONS`). For the thesis design (across hcr,
        the reference role): one row per measure, group and ff.
    """
    from pipeline.subjective.config import friedman_across

    choice = friedman_across(cfg, design)
    across = choice.factor
    others = [f for f in design.factors if f != across]
    levels = list(design.within[across])
    rows = []
    for measure in MEASURES:
        for group in table_groups(design, all_first=True):
            in_group = group_rows(scored, group)
            for rest in itertools.product(*(design.within[f] for f in others)):
                mask = np.ones(len(in_group), dtype=bool)
                for factor, level in zip(others, rest):
                    mask &= (in_group[factor] == level).to_numpy()
                data = in_group[mask]
                if len(levels) < _FRIEDMAN_MIN_LEVELS:
                    res = _friedman_not_computed(data, measure, across, len(levels))
                else:
                    within = pd.Categorical(data[across], categories=levels)
                    res = friedman(data.assign(**{across: within}), dv=measure, within=across, subject="participant")
                rows.append({
                    "measure": measure, "group": group, **dict(zip(others, rest)),
                    "chi2": res.chi2, "df": res.df, "p": res.p,
                    "kendall_w": res.kendall_w, "n": res.n, "n_excluded": res.n_excluded,
                    "sig": significance_mark(res.p, cfg.significance_strong, cfg.significance_weak),
                    "note": res.note, "across": across, "across_reason": choice.reason,
                })
    return pd.DataFrame(rows)


def _friedman_not_computed(data: pd.DataFrame, measure: str, factor: str, k: int):
    from pipeline.stats.nonparametric import FriedmanResult

    wide = data.pivot(index="participant", columns=factor, values=measure)
    complete = int(wide.notna().all(axis=1).sum()) if wide.shape[1] == k else 0
    return FriedmanResult(np.nan, k - 1, np.nan, np.nan, complete, n_excluded=wide.shape[0] - complete,
                          note=f"{factor} has {k} levels; the Friedman test needs at least {_FRIEDMAN_MIN_LEVELS}")


WILCOXON_COLUMNS = ["measure", "factor", "group", "level_a", "level_b", "n", "V", "z", "estimate", "p", "p_adj",
                    "n_excluded", "apa", "friedman_followup"]


def wilcoxon_factors(cfg, design) -> list[str]:
    """The compared factors of the Wilcoxon table in order: the Friedman factor first, then the others as declared."""
    from pipeline.subjective.config import friedman_across

    across = friedman_across(cfg, design).factor
    return [across, *(f for f in design.factors if f != across)]


def pairwise_wilcoxon_within(scored: pd.DataFrame, cfg, design) -> pd.DataFrame:
    """Wilcoxon signed-rank tests between the levels of each within factor, Holm within each family.

    For every measure, group ('all' and each design group; only 'all' with one group), within
    factor (``factor``; the Friedman factor first, :func:`wilcoxon_factors`) and combination of
    the other factors' levels (their columns; the compared factor's column is empty): every
    pair of its levels, by :func:`~pipeline.stats.nonparametric.pairwise_wilcoxon` (R
    ``wilcox.test(paired = TRUE, exact = FALSE, correct = TRUE)``, zero differences dropped,
    participants without a value at every level of the factor left out and counted in
    ``n_excluded``) with Holm over the pairs of that family. The rows of the Friedman factor
    (:func:`~pipeline.subjective.config.friedman_across`; ``friedman_followup`` True) are the
    follow-ups of each Friedman test of :func:`friedman_within`; for a two-level factor (the
    thesis's FF) the test itself. ``estimate`` is the median of the differences a - b of the
    participants used (zeros included), signed like ``z``; ``apa`` is ``z = z, p`` with the
    adjusted p.

    Returns
    -------
    DataFrame
        Columns ``measure, factor, group, <factors>, level_a, level_b, n, V, z, estimate, p,
        p_adj, n_excluded, apa, friedman_followup``.
    """
    from pipeline.stats.apa import apa_z
    from pipeline.stats.nonparametric import _pairwise_wilcoxon

    follows = wilcoxon_factors(cfg, design)[0]
    rows = []
    for measure in MEASURES:
        for group in table_groups(design, all_first=True):
            in_group = group_rows(scored, group)
            for factor in wilcoxon_factors(cfg, design):
                levels = list(design.within[factor])
                others = [f for f in design.factors if f != factor]
                for rest in itertools.product(*(design.within[f] for f in others)):
                    mask = np.ones(len(in_group), dtype=bool)
                    for other, level in zip(others, rest):
                        mask &= (in_group[other] == level).to_numpy()
                    data = in_group[mask]
                    data = data.assign(**{factor: pd.Categorical(data[factor], categories=levels)})
                    # the tests and the array they used (the differences' medians), reshaped once
                    pairs, used = _pairwise_wilcoxon(data, measure, factor, "participant", "holm")
                    position = {lv: i for i, lv in enumerate(levels)}
                    for pair in pairs.to_dict("records"):
                        i, j = position[pair["level_a"]], position[pair["level_b"]]
                        diff = used[:, i] - used[:, j]
                        rows.append({
                            "measure": measure, "factor": factor, "group": group,
                            **{f: "" for f in design.factors}, **dict(zip(others, rest)),
                            "level_a": pair["level_a"], "level_b": pair["level_b"], "n": pair["n"], "V": pair["V"],
                            "z": pair["z"], "estimate": float(np.median(diff)) if diff.size else np.nan,
                            "p": pair["p"], "p_adj": pair["p_adj"], "n_excluded": pair["n_excluded"],
                            "apa": apa_z(pair["z"], pair["p_adj"]), "friedman_followup": factor == follows,
                        })
    columns = WILCOXON_COLUMNS[:3] + list(design.factors) + WILCOXON_COLUMNS[3:]
    return pd.DataFrame(rows, columns=columns)


def dunn_between_groups(scored: pd.DataFrame, design) -> pd.DataFrame:
    """Dunn's test between every pair of groups, per measure and condition (after Kruskal-Wallis).

    Only meaningful with more than two groups (with two, the Kruskal-Wallis test is the pair's
    test). Tie-corrected z on the ranks of the Kruskal-Wallis test of the cell
    (:func:`~pipeline.stats.nonparametric.dunn_test`), Holm over the group pairs of each
    measure and condition. Columns ``measure, <factors>, level_a, level_b, n_a, n_b,
    mean_rank_a, mean_rank_b, z, p, p_adj``.
    """
    from pipeline.stats.nonparametric import dunn_test

    parts = []
    for measure in MEASURES:
        for condition in conditions(design):
            cell = condition_rows(scored, design, condition)
            cell = cell.assign(group=pd.Categorical(cell["group"].astype(str), categories=list(design.groups)))
            pairs = dunn_test(cell, measure, "group", padjust="holm")
            parts.append(pairs.assign(measure=measure, **_levels(design, condition)))
    out = pd.concat(parts, ignore_index=True)
    front = ["measure", *design.factors]
    return out[front + [c for c in out.columns if c not in front]]
