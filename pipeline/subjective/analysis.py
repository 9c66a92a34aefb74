"""Statistics of the subjective measures (METHOD.md section 8): pure functions on the scored table.

The scored table is the output of :func:`~pipeline.subjective.questionnaire.score_van_der_laan`
(one row per participant and condition; NaN = unknown). Every test uses the values that are
available and reports its n: missing answers are excluded, never filled in.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.stats.nonparametric import friedman, kruskal_wallis, significance_mark
from pipeline.stats.reliability import cronbach_alpha

#: The measures analysed, in table order.
MEASURES = ("cars", "satisfaction", "usefulness")
#: The label of "both groups together" in the tables.
ALL_GROUPS = "all"
#: Columns of the reliability table taken from :func:`~pipeline.stats.reliability.cronbach_alpha`.
_RELIABILITY_COLUMNS = ("alpha", "n", "n_excluded", "k", "ci_low", "ci_high", "note")


def conditions(cfg) -> list[tuple[str, float]]:
    """The (hcr, ff) conditions in table and figure order: HCRs slowest, gains within each."""
    return [(hcr, ff) for hcr in cfg.hcrs for ff in cfg.ff_gains]


def condition_rows(scored: pd.DataFrame, hcr: str, ff: float) -> pd.DataFrame:
    """The rows of one condition."""
    return scored[(scored["hcr"] == hcr) & (scored["ff"] == ff)]


def group_rows(scored: pd.DataFrame, group: str) -> pd.DataFrame:
    """The rows of one group, or all rows for :data:`ALL_GROUPS`."""
    return scored if group == ALL_GROUPS else scored[scored["group"] == group]


def descriptives(scored: pd.DataFrame, cfg) -> pd.DataFrame:
    """Median, quartiles, IQR and mean per measure, group and condition, on available values.

    Groups are ``cfg.groups`` and ``'all'`` (both together). Quartiles use
    :py:func:`numpy.quantile` with ``cfg.quantile_method`` (default ``'linear'``, R's type 7).

    Columns ``measure, group, hcr, ff, n, median, q1, q3, iqr, mean, n_missing``
    (``n`` values available, ``n_missing`` unknown; all statistics NaN when n = 0).
    """
    rows = []
    for measure in MEASURES:
        for group in [*cfg.groups, ALL_GROUPS]:
            in_group = group_rows(scored, group)
            for hcr, ff in conditions(cfg):
                values = condition_rows(in_group, hcr, ff)[measure]
                available = values.dropna().to_numpy(dtype=float)
                stats = dict.fromkeys(("median", "q1", "q3", "iqr", "mean"), np.nan)
                if available.size:
                    q1, median, q3 = np.quantile(available, [0.25, 0.5, 0.75], method=cfg.quantile_method)
                    stats = {"median": median, "q1": q1, "q3": q3, "iqr": q3 - q1, "mean": available.mean()}
                rows.append({
                    "measure": measure, "group": group, "hcr": hcr, "ff": ff, "n": int(available.size),
                    **stats, "n_missing": int(values.size - available.size),
                })
    return pd.DataFrame(rows)


def reliability(scored: pd.DataFrame, cfg) -> pd.DataFrame:
    """Cronbach's alpha per Van der Laan scale and condition, all participants, complete item sets.

    Columns ``scale, hcr, ff, alpha, n, n_excluded, k, ci_low, ci_high, note``.
    """
    rows = []
    for scale, items in (("usefulness", cfg.usefulness_items), ("satisfaction", cfg.satisfaction_items)):
        for hcr, ff in conditions(cfg):
            res = cronbach_alpha(condition_rows(scored, hcr, ff)[list(items)])
            rows.append({"scale": scale, "hcr": hcr, "ff": ff, **{c: res[c] for c in _RELIABILITY_COLUMNS}})
    return pd.DataFrame(rows)


def kruskal_between_groups(scored: pd.DataFrame, cfg) -> pd.DataFrame:
    """Kruskal-Wallis between the two driver groups, per measure and condition.

    Columns ``measure, hcr, ff, H, df, p, sig, n_<group> ..., note`` (available values only).
    """
    rows = []
    for measure in MEASURES:
        for hcr, ff in conditions(cfg):
            res = kruskal_wallis(condition_rows(scored, hcr, ff), dv=measure, between="group").iloc[0]
            rows.append({
                "measure": measure, "hcr": hcr, "ff": ff, "H": res["H"], "df": int(res["df"]), "p": res["p"],
                "sig": significance_mark(res["p"], cfg.significance_strong, cfg.significance_weak),
                **{f"n_{g}": int(res[f"n_{g}"]) for g in cfg.groups},
                "note": res["note"],
            })
    return pd.DataFrame(rows)


def friedman_across_hcr(scored: pd.DataFrame, cfg) -> pd.DataFrame:
    """Friedman across the HCRs at each feedforward gain, for all participants and per group.

    Participants without a value at every HCR (for that measure and gain) are excluded and
    counted in ``n_excluded``.

    Columns ``measure, group, ff, chi2, df, p, kendall_w, n, n_excluded, sig, note``.
    """
    rows = []
    for measure in MEASURES:
        for group in [ALL_GROUPS, *cfg.groups]:
            in_group = group_rows(scored, group)
            for ff in cfg.ff_gains:
                res = friedman(in_group[in_group["ff"] == ff], dv=measure, within="hcr", subject="participant")
                rows.append({
                    "measure": measure, "group": group, "ff": ff, "chi2": res.chi2, "df": res.df, "p": res.p,
                    "kendall_w": res.kendall_w, "n": res.n, "n_excluded": res.n_excluded,
                    "sig": significance_mark(res.p, cfg.significance_strong, cfg.significance_weak),
                    "note": res.note,
                })
    return pd.DataFrame(rows)
