"""Rank-based tests for ordinal ratings (METHOD.md section 8, subjective measures).

* :func:`kruskal_wallis`: independent groups (driver group) at one condition.
* :func:`friedman`: one within factor (HCR) over the same subjects, with Kendall's W.
* :func:`pairwise_wilcoxon`: follow-up of a Friedman test, every pair of levels (Holm).
* :func:`dunn_test`: follow-up of a Kruskal-Wallis test with more than two groups (Holm).
* :func:`correct_family`: adjust a column of p-values of several tests as one family.
* :func:`significance_mark`: the thesis's ``**`` / ``*`` / ``-`` marks.

Both tests take long-format data in the pingouin convention (``data, dv, within, subject,
between``), drop what cannot be used (missing values; subjects incomplete over the within
levels) and report how many observations or subjects were used and how many were left out,
so that a reader of the table sees the effective sample size.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np
import pandas as pd
import scipy.stats

from pipeline.stats.distributions import normal_two_sided_p
from pipeline.stats.multitest import adjust_pvalues

__all__ = ["FriedmanResult", "correct_family", "dunn_test", "friedman", "kruskal_wallis", "pairwise_wilcoxon",
           "significance_mark"]


def significance_mark(p: float, strong: float = 0.01, weak: float = 0.05) -> str:
    """Significance mark as printed in the thesis tables.

    Parameters
    ----------
    p : float
        p-value.
    strong, weak : float
        Thresholds (default .01 and .05).

    Returns
    -------
    mark : str
        ``'**'`` when ``p < strong``, ``'*'`` when ``strong <= p <= weak`` (the upper bound is
        inclusive, as in the thesis), ``'-'`` otherwise, including a missing (NaN) p.

    Examples
    --------
    >>> [significance_mark(p) for p in (0.001, 0.01, 0.05, 0.051, float("nan"))]
    ['**', '*', '*', '-', '-']
    """
    if p is None or not np.isfinite(p):
        return "-"
    if p < strong:
        return "**"
    if p <= weak:
        return "*"
    return "-"


def _declared_levels(column: pd.Series) -> list:
    """A categorical column's categories (used or not), else the values in order of appearance."""
    return list(column.cat.categories) if isinstance(column.dtype, pd.CategoricalDtype) else list(pd.unique(column))


def kruskal_wallis(data: pd.DataFrame, dv: str, between: str) -> pd.DataFrame:
    """Kruskal-Wallis H test between independent groups.

    Parameters
    ----------
    data : :py:class:`pandas.DataFrame`
        Long-format data, one row per observation.
    dv : str
        Column of the dependent variable (ordinal or continuous). Rows where it is NaN are
        excluded and counted in ``n_missing``.
    between : str
        Column of the grouping factor. Groups are taken in order of appearance (or the category
        order of a categorical column, so that a group with no observation still appears).

    Returns
    -------
    stats : :py:class:`pandas.DataFrame`
        One row (index ``'Kruskal'``):

        * ``'H'``: the H statistic, corrected for ties
        * ``'df'``: degrees of freedom, number of groups - 1
        * ``'p'``: p-value from the chi-squared approximation
        * ``'n'``: observations used; ``'n_missing'``: rows with a NaN ``dv``
        * ``'n_<group>'``: observations used per group
        * ``'note'``: why H is NaN, if it is ('' otherwise)

    Notes
    -----
    With N observations ranked together (mid-ranks for ties), R_j the rank sum and n_j the size
    of group j:

    .. math::

        H_0 = \\frac{12}{N(N+1)} \\sum_j \\frac{R_j^2}{n_j} - 3(N+1), \\qquad
        H = \\frac{H_0}{1 - \\sum_t (t^3 - t) / (N^3 - N)}

    where t runs over the sizes of the groups of tied values. Under the null hypothesis of
    identical distributions H follows approximately a chi-squared distribution with (groups -
    1) degrees of freedom (the approximation is rough when a group has fewer than ~5
    observations). H is NaN, with a note, when a group has no observation or all values are
    tied.

    Computed with :py:func:`scipy.stats.kruskal`, which matches R ``kruskal.test`` and
    :py:func:`pingouin.kruskal`.

    References
    ----------
    Kruskal, W. H., & Wallis, W. A. (1952). Use of ranks in one-criterion variance analysis.
    Journal of the American Statistical Association, 47(260), 583-621.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"rating": [1, 2, 3, 4, 5, 6], "group": list("aaabbb")})
    >>> kruskal_wallis(df, dv="rating", between="group")[["H", "df", "p", "n_a", "n_b"]].round(4)
                  H  df       p  n_a  n_b
    Kruskal  3.8571   1  0.0495    3    3
    """
    values = pd.to_numeric(data[dv], errors="raise").astype(float)
    groups = data[between]
    levels = _declared_levels(groups)
    if len(levels) < 2:
        raise ValueError(f"kruskal_wallis needs at least two groups in '{between}', got {levels}")
    usable = values.notna()
    samples = [values[usable & (groups == level)].to_numpy() for level in levels]
    sizes = [len(s) for s in samples]
    note = ""
    H = p = math.nan
    if min(sizes) == 0:
        empty = [str(level) for level, size in zip(levels, sizes) if size == 0]
        note = f"no observation in group(s) {', '.join(empty)}"
    elif np.unique(np.concatenate(samples)).size == 1:
        note = "all values tied"
    else:
        H, p = (float(v) for v in scipy.stats.kruskal(*samples))
    row = {"H": H, "df": len(levels) - 1, "p": p, "n": int(sum(sizes)), "n_missing": int((~usable).sum())}
    row.update({f"n_{level}": size for level, size in zip(levels, sizes)})
    row["note"] = note
    return pd.DataFrame([row], index=["Kruskal"])


def _complete_wide(data: pd.DataFrame, dv: str, within: str, subject: str, levels: list, caller: str):
    """Subjects x levels array of the subjects with a value at every level, and the excluded subjects."""
    duplicated = data.duplicated([subject, within], keep=False)
    if duplicated.any():
        first = data.loc[duplicated, [subject, within]].iloc[0].tolist()
        raise ValueError(f"{caller}: more than one row for {subject}={first[0]!r}, {within}={first[1]!r}")
    values = pd.to_numeric(data[dv], errors="raise").astype(float)
    wide = (
        pd.DataFrame({"s": data[subject].to_numpy(), "w": data[within].to_numpy(), "v": values.to_numpy()})
        .pivot(index="s", columns="w", values="v")
        .reindex(columns=levels)
    )
    complete = wide.notna().all(axis=1)
    return wide[complete].to_numpy(), tuple(wide.index[~complete])


class _FriedmanFields(NamedTuple):
    chi2: float
    df: int
    p: float
    kendall_w: float
    n: int


class FriedmanResult(_FriedmanFields):
    """``(chi2, df, p, kendall_w, n)``; also ``n_excluded``, ``excluded`` and ``note``.

    Unpacks as the five-tuple; the attributes say which subjects were left out and why a
    statistic is NaN.
    """

    def __new__(cls, chi2, df, p, kendall_w, n, n_excluded=0, excluded=(), note=""):
        self = super().__new__(cls, chi2, df, p, kendall_w, n)
        self.n_excluded = int(n_excluded)
        self.excluded = tuple(excluded)
        self.note = note
        return self


def friedman(data: pd.DataFrame, dv: str, within: str, subject: str) -> FriedmanResult:
    """Friedman test for one within-subject factor, with Kendall's coefficient of concordance.

    Parameters
    ----------
    data : :py:class:`pandas.DataFrame`
        Long-format data, at most one row per subject and level of ``within``.
    dv : str
        Column of the dependent variable.
    within : str
        Column of the within-subject factor (k >= 3 levels; a categorical column's categories
        fix the levels, so a level nobody has still makes every subject incomplete).
    subject : str
        Column of the subject identifier.

    Returns
    -------
    result : :class:`FriedmanResult`
        ``chi2`` (tie-corrected Friedman statistic), ``df`` = k - 1, ``p`` (chi-squared
        approximation), ``kendall_w`` (tie-corrected), ``n`` (subjects used); attributes
        ``n_excluded`` and ``excluded`` (subjects without a value at every level, left out
        entirely: listwise deletion, as pingouin and JASP) and ``note`` (why the statistics
        are NaN, if they are).

    Notes
    -----
    Each subject's k values are ranked (mid-ranks for ties); R_j is the rank sum of level j
    over the n subjects, and t runs over the sizes of the tie groups within a subject:

    .. math::

        \\chi^2_F = \\frac{\\frac{12}{n k (k+1)} \\sum_j R_j^2 - 3 n (k+1)}
                         {1 - \\sum t^3 - t \\,/\\, (n k (k^2 - 1))}, \\qquad
        W = \\frac{\\chi^2_F}{n (k - 1)}

    W is Kendall's coefficient of concordance corrected for ties, which is the W of
    :py:func:`pingouin.friedman` (pingouin writes it as
    (12 S - 3 n^2 k (k+1)^2) / (n^2 k (k^2-1) - n T) with S = sum R_j^2 and T the tie sum,
    and gets its Q as n (k - 1) W). The statistic is that of
    :py:func:`scipy.stats.friedmanchisquare` and R ``friedman.test``. NaN (with a note) when
    fewer than 2 subjects are complete or every subject gives the same value at every level.

    References
    ----------
    Friedman, M. (1937). The use of ranks to avoid the assumption of normality implicit in the
    analysis of variance. Journal of the American Statistical Association, 32(200), 675-701.
    Kendall, M. G., & Babington Smith, B. (1939). The problem of m rankings. The Annals of
    Mathematical Statistics, 10(3), 275-287.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"subj": [1, 1, 1, 2, 2, 2, 3, 3, 3],
    ...                    "hcr": list("abcabcabc"),
    ...                    "rating": [1, 2, 3, 1, 3, 2, 1, 2, 3]})
    >>> res = friedman(df, dv="rating", within="hcr", subject="subj")
    >>> round(res.chi2, 4), res.df, round(res.p, 4), round(res.kendall_w, 4), res.n
    (4.6667, 2, 0.097, 0.7778, 3)
    """
    within_col = data[within]
    levels = _declared_levels(within_col)
    k = len(levels)
    if k < 3:
        raise ValueError(f"friedman needs at least three levels of '{within}', got {levels}")
    used, excluded = _complete_wide(data, dv, within, subject, levels, "friedman")
    n = used.shape[0]
    df = k - 1
    chi2 = p = w = math.nan
    note = ""
    if n < 2:
        note = f"{n} complete subject(s); at least 2 needed"
    elif (used == used[:, :1]).all():
        note = "every subject gives the same value at every level"
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            chi2, p = (float(v) for v in scipy.stats.friedmanchisquare(*used.T))
        w = chi2 / (n * (k - 1))
    return FriedmanResult(chi2, df, p, w, n, n_excluded=len(excluded), excluded=excluded, note=note)


def pairwise_wilcoxon(data: pd.DataFrame, dv: str, within: str, subject: str, padjust: str = "holm") -> pd.DataFrame:
    """Wilcoxon signed-rank test of every pair of levels of a within factor (after Friedman).

    Parameters
    ----------
    data : :py:class:`pandas.DataFrame`
        Long-format data, at most one row per subject and level of ``within``.
    dv, within, subject : str
        As :func:`friedman`. The same subjects as the Friedman test are used: those with a
        value at every level (listwise deletion).
    padjust : {'holm', 'bonferroni', 'none'}
        Adjustment over the k (k - 1) / 2 pairs (one family).

    Returns
    -------
    pairs : :py:class:`pandas.DataFrame`
        One row per pair of levels, in level order: ``level_a``, ``level_b``, ``n`` (subjects
        with a non-zero difference a - b), ``V`` (sum of the ranks of the positive
        differences, R's statistic), ``z`` (continuity-corrected normal score, positive when a
        tends to exceed b), ``p`` (two-sided), ``p_adj``, ``n_excluded`` (incomplete subjects
        left out). ``V``, ``z`` and ``p`` are NaN when every difference is zero (not counted in
        the family).

    Notes
    -----
    Zero differences are dropped, the n others ranked by absolute value (mid-ranks for ties),
    V = sum of the ranks of the positive ones, and with t the sizes of the tie groups

    .. math::

        z = \\frac{V - n(n+1)/4 - \\tfrac12 \\operatorname{sign}(V - n(n+1)/4)}
                 {\\sqrt{n(n+1)(2n+1)/24 - \\sum (t^3 - t)/48}}, \\qquad p = 2\\,P(Z > |z|).

    This is R ``wilcox.test(a, b, paired = TRUE, exact = FALSE, correct = TRUE)``; p is
    computed with :py:func:`scipy.stats.wilcoxon` (``zero_method="wilcox"``,
    ``correction=True``, ``method="asymptotic"``), which implements the same formula.

    References
    ----------
    Wilcoxon, F. (1945). Individual comparisons by ranking methods. Biometrics Bulletin, 1(6),
    80-83. Holm, S. (1979), see :func:`pipeline.stats.multitest.adjust_pvalues`.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"subj": [s for s in range(6) for _ in range(3)], "hcr": list("abc") * 6,
    ...                    "rating": [1, 2, 4, 2, 3, 5, 1, 1, 3, 2, 4, 4, 3, 3, 5, 1, 2, 2]})
    >>> pairwise_wilcoxon(df, "rating", "hcr", "subj")[["level_a", "level_b", "n", "V", "p", "p_adj"]].round(4)
      level_a level_b  n    V       p   p_adj
    0       a       b  4  0.0  0.0890  0.1437
    1       a       c  6  0.0  0.0335  0.1005
    2       b       c  4  0.0  0.0719  0.1437
    """
    return _pairwise_wilcoxon(data, dv, within, subject, padjust)[0]


def _pairwise_wilcoxon(data: pd.DataFrame, dv: str, within: str, subject: str, padjust: str) -> tuple[pd.DataFrame, np.ndarray]:
    """:func:`pairwise_wilcoxon` and the subjects x levels array it tested (the subjects used), for
    callers that need the differences too (without reshaping the data a second time)."""
    levels = _declared_levels(data[within])
    if len(levels) < 2:
        raise ValueError(f"pairwise_wilcoxon needs at least two levels of '{within}', got {levels}")
    used, excluded = _complete_wide(data, dv, within, subject, levels, "pairwise_wilcoxon")
    rows = []
    for i, j in _pairs(len(levels)):
        differences = used[:, i] - used[:, j]
        differences = differences[differences != 0]
        n = len(differences)
        V = z = p = math.nan
        if n:
            ranks = scipy.stats.rankdata(np.abs(differences))
            V = float(ranks[differences > 0].sum())
            _, ties = np.unique(ranks, return_counts=True)
            sigma = math.sqrt(n * (n + 1) * (2 * n + 1) / 24 - np.sum(ties**3 - ties) / 48)
            centred = V - n * (n + 1) / 4
            z = (centred - 0.5 * np.sign(centred)) / sigma if sigma > 0 else math.nan
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # scipy's small-sample note
                p = float(scipy.stats.wilcoxon(differences, zero_method="wilcox", correction=True,
                                               method="asymptotic").pvalue)
        rows.append(dict(level_a=levels[i], level_b=levels[j], n=n, V=V, z=z, p=p))
    pairs = pd.DataFrame(rows, columns=["level_a", "level_b", "n", "V", "z", "p"])
    pairs["p_adj"] = adjust_pvalues(pairs["p"], padjust)
    pairs["n_excluded"] = len(excluded)
    return pairs, used


def dunn_test(data: pd.DataFrame, dv: str, between: str, padjust: str = "holm") -> pd.DataFrame:
    """Dunn's test of every pair of groups (after a Kruskal-Wallis test), tie-corrected.

    Parameters
    ----------
    data : :py:class:`pandas.DataFrame`
        Long-format data, one row per observation; NaN ``dv`` rows are excluded (as in
        :func:`kruskal_wallis`).
    dv, between : str
        Dependent variable and grouping column (groups in order of appearance or category
        order).
    padjust : {'holm', 'bonferroni', 'none'}
        Adjustment over the g (g - 1) / 2 pairs (one family).

    Returns
    -------
    pairs : :py:class:`pandas.DataFrame`
        One row per pair of groups, in level order: ``level_a``, ``level_b``, ``n_a``,
        ``n_b``, ``mean_rank_a``, ``mean_rank_b``, ``z`` (positive when a ranks higher),
        ``p`` (two-sided), ``p_adj``. A pair with an empty group, or data that are all tied,
        has NaN z and p.

    Notes
    -----
    All N observations are ranked together (mid-ranks for ties); with R̄ the mean rank of a
    group and t the sizes of the tie groups

    .. math::

        z_{ab} = \\frac{\\bar R_a - \\bar R_b}
                       {\\sqrt{\\left(\\frac{N(N+1)}{12} - \\frac{\\sum (t^3 - t)}{12 (N - 1)}\\right)
                              \\left(\\frac{1}{n_a} + \\frac{1}{n_b}\\right)}},
        \\qquad p = 2\\,P(Z > |z|),

    the ranks of the Kruskal-Wallis test, so the follow-up is consistent with it. This is the
    statistic of R ``dunn.test`` and ``FSA::dunnTest`` (two-sided p); the tests compare with
    the formula computed in base R in ``tests/fixtures/anova/make_fixtures.R``.

    References
    ----------
    Dunn, O. J. (1964). Multiple comparisons using rank sums. Technometrics, 6(3), 241-252.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"rating": [1, 2, 2, 3, 3, 4, 5, 5, 6], "group": list("aaabbbccc")})
    >>> dunn_test(df, "rating", "group")[["level_a", "level_b", "z", "p", "p_adj"]].round(4)
      level_a level_b       z       p   p_adj
    0       a       b -1.3587  0.1742  0.3485
    1       a       c -2.7175  0.0066  0.0197
    2       b       c -1.3587  0.1742  0.3485
    """
    values = pd.to_numeric(data[dv], errors="raise").astype(float)
    groups = data[between]
    levels = _declared_levels(groups)
    if len(levels) < 2:
        raise ValueError(f"dunn_test needs at least two groups in '{between}', got {levels}")
    usable = values.notna().to_numpy()
    x = values.to_numpy()[usable]
    codes = pd.Categorical(groups[usable], categories=levels).codes
    ranks = scipy.stats.rankdata(x)
    N = len(x)
    _, ties = np.unique(x, return_counts=True)
    variance = N * (N + 1) / 12 - np.sum(ties.astype(float) ** 3 - ties) / (12 * (N - 1)) if N > 1 else 0.0
    sizes = np.bincount(codes, minlength=len(levels))
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_ranks = np.bincount(codes, weights=ranks, minlength=len(levels)) / sizes
    rows = []
    for i, j in _pairs(len(levels)):
        z = math.nan
        if sizes[i] and sizes[j] and variance > 0:
            z = (mean_ranks[i] - mean_ranks[j]) / math.sqrt(variance * (1 / sizes[i] + 1 / sizes[j]))
        rows.append(dict(level_a=levels[i], level_b=levels[j], n_a=int(sizes[i]), n_b=int(sizes[j]),
                         mean_rank_a=mean_ranks[i], mean_rank_b=mean_ranks[j], z=z,
                         p=float(normal_two_sided_p(z))))
    pairs = pd.DataFrame(rows)
    pairs["p_adj"] = adjust_pvalues(pairs["p"], padjust)
    return pairs


def correct_family(table: pd.DataFrame, p: str = "p", method: str = "holm", by=None,
                   out: str | None = None) -> pd.DataFrame:
    """Adjust a column of p-values of several tests as one family (or one family per ``by`` group).

    Parameters
    ----------
    table : :py:class:`pandas.DataFrame`
        One row per test (e.g. the Kruskal-Wallis tests of every measure x condition).
    p : str
        Column of the p-values. NaN (untested) rows are left NaN and not counted.
    method : {'holm', 'bonferroni', 'none'}
        Adjustment (:func:`pipeline.stats.multitest.adjust_pvalues`).
    by : str or list of str, optional
        Columns whose combinations are separate families; default: the whole table.
    out : str, optional
        Name of the new column (default ``p_<method>``).

    Returns
    -------
    :py:class:`pandas.DataFrame`
        A copy of ``table`` with the adjusted column added.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"measure": ["a", "a", "b", "b"], "p": [0.01, 0.04, 0.03, 0.005]})
    >>> correct_family(t)["p_holm"].round(3).tolist()
    [0.03, 0.06, 0.06, 0.02]
    >>> correct_family(t, by="measure")["p_holm"].round(3).tolist()
    [0.02, 0.04, 0.03, 0.01]
    """
    out = out or f"p_{method}"
    result = table.copy()
    if by is None:
        result[out] = adjust_pvalues(result[p], method)
        return result
    result[out] = np.nan
    for _, index in result.groupby(by, sort=False, dropna=False).groups.items():
        result.loc[index, out] = adjust_pvalues(result.loc[index, p], method)
    return result


def _pairs(k: int):
    return [(i, j) for i in range(k) for j in range(i + 1, k)]
