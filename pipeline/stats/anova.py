"""Mixed ANOVA (within factors x at most one between factor), Type III, as R ``afex::aov_ez``.

The ANOVA is computed on a subjects x cells array (one row per subject, one column per
combination of within-factor levels). Every within term gets orthonormal contrasts (Kronecker
products of per-factor Helmert contrasts); projecting each subject's cell vector on them turns the
repeated-measures ANOVA into one small multivariate linear model per term, whose intercept is the
term and whose group effect is the group x term interaction. This is what R's ``car::Anova`` does
for ``afex::aov_ez`` (METHOD.md section 8).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pandas as pd
from pipeline.errors import PipelineError
from pipeline.stats.distributions import chi2_sf, f_sf

RESULT_COLUMNS = [
    "effect", "ss", "df1", "df2", "F", "p", "pes", "ges",
    "mauchly_w", "mauchly_p", "eps_gg", "df1_gg", "df2_gg", "p_gg", "eps_hf", "p_hf",
    "correction", "ss_error", "apa", "note",
]
CORRECTIONS = ("auto", "none", "gg", "hf")


@dataclass(frozen=True)
class WideDesign:
    """A validated complete design: one row of ``values`` per subject, one column per cell.

    ``cells`` lists the within-level combinations of the columns (first within factor varying
    slowest, i.e. the order of ``np.kron``); ``group_codes[i]`` indexes ``group_levels`` for
    subject ``subjects[i]`` (all zeros without a between factor).
    """

    values: np.ndarray
    subjects: list
    within: list[str]
    within_levels: dict[str, list]
    cells: list[tuple]
    between: str | None
    group_levels: list
    group_codes: np.ndarray


def _levels(column: pd.Series) -> list:
    # Level order does not change any statistic (orthonormal contrasts); it only orders tables.
    if isinstance(column.dtype, pd.CategoricalDtype):
        return [c for c in column.cat.categories if (column == c).any()]
    return list(pd.unique(column))


def _show(value) -> str:
    """repr of a level or subject id without numpy's wrapper (np.int64(3) -> 3)."""
    return repr(value.item() if isinstance(value, np.generic) else value)


def _cell_text(factors: list[str], levels: tuple) -> str:
    return ", ".join(f"{f}={v}" for f, v in zip(factors, levels))


def wide_design(data: pd.DataFrame, dv: str, subject: str, within, between: str | None = None) -> WideDesign:
    """Validate long-format data and reshape it to a subjects x cells array.

    Every problem that would make the ANOVA silently drop or invent data raises
    :class:`~pipeline.errors.PipelineError` naming the column, row (1-based position in
    ``data``), subject and cell: a missing column, an empty factor or subject value, a factor
    with one level, a non-numeric or missing ``dv``, a subject in two groups, a duplicated
    (subject, cell), a subject missing a cell, too few subjects for an error term.
    """
    within = [within] if isinstance(within, str) else list(within or [])
    if not within:
        raise PipelineError("at least one within-subject factor is needed", hint="pass within=[...]")
    factors = within + ([between] if between else [])
    named = [dv, subject, *factors]
    if len(set(named)) != len(named):
        raise PipelineError(f"dv, subject, within and between columns must be distinct (got {named})")
    for column in named:
        if column not in data.columns:
            raise PipelineError(f"column not found; available: {', '.join(map(str, data.columns))}", column=column)
    frame = data[named].reset_index(drop=True)
    for column in [subject, *factors]:
        empty = frame.index[frame[column].isna()]
        if len(empty):
            raise PipelineError("empty value", row=int(empty[0]) + 1, column=column,
                                hint="every row needs a subject and a level of every factor")
    for factor in factors:
        if frame[factor].nunique() < 2:
            raise PipelineError(
                f"factor has a single level ({_show(frame[factor].iloc[0])}); an effect needs two or more",
                column=factor, hint="drop the factor from the design")

    values = pd.to_numeric(frame[dv], errors="coerce")
    bad = frame.index[~np.isfinite(values)]
    if len(bad):
        i = int(bad[0])
        raise PipelineError(
            f"value {_show(frame[dv].iloc[i])} of subject {_show(frame[subject].iloc[i])} in cell "
            f"({_cell_text(within, tuple(frame.loc[i, within]))}) is not a finite number",
            row=i + 1, column=dv, hint="ANOVA needs one numeric value per subject and cell; fix or remove the subject")

    if between:
        groups_per_subject = frame.groupby(subject, sort=False)[between].nunique()
        if (groups_per_subject > 1).any():
            who = groups_per_subject.index[groups_per_subject > 1][0]
            seen = ", ".join(map(_show, pd.unique(frame.loc[frame[subject] == who, between])))
            raise PipelineError(f"subject {_show(who)} appears in several groups ({seen})", column=between,
                                hint="a between-subject factor must be constant per subject")

    duplicated = frame.duplicated([subject, *within], keep="first")
    if duplicated.any():
        i = int(np.flatnonzero(duplicated)[0])
        raise PipelineError(
            f"subject {_show(frame[subject].iloc[i])} has more than one value in cell "
            f"({_cell_text(within, tuple(frame.loc[i, within]))})",
            row=i + 1, hint="aggregate repetitions (e.g. the mean per subject and cell) before the ANOVA")

    within_levels = {f: _levels(frame[f]) for f in within}
    cells = list(itertools.product(*within_levels.values()))
    subjects = _levels(frame[subject])
    full_index = pd.MultiIndex.from_tuples([(s, *c) for s in subjects for c in cells])
    wide = values.set_axis(pd.MultiIndex.from_frame(frame[[subject, *within]])).reindex(full_index)
    wide = wide.to_numpy(float).reshape(len(subjects), len(cells))
    holes = np.argwhere(np.isnan(wide))
    if len(holes):
        s, c = holes[0]
        raise PipelineError(
            f"subject {_show(subjects[s])} has no value in cell ({_cell_text(within, cells[c])}); "
            f"{len(holes)} subject-cell value(s) missing in total",
            column=dv, hint="the design must be complete: add the value or remove the subject from all cells")

    if between:
        group_of = frame.drop_duplicates(subject).set_index(subject)[between].reindex(subjects)
        group_levels = _levels(frame[between])
        group_codes = pd.Categorical(group_of, categories=group_levels).codes.astype(int)
    else:
        group_levels, group_codes = [None], np.zeros(len(subjects), dtype=int)
    n_error = len(subjects) - len(group_levels)
    if n_error < 1:
        counts = dict(zip(map(str, group_levels), np.bincount(group_codes, minlength=len(group_levels)).tolist()))
        raise PipelineError(
            f"too few subjects: {len(subjects)} subject(s) in {len(group_levels)} group(s) {counts} leave no "
            "degrees of freedom for the error term", column=subject, hint="needs more subjects than groups")
    return WideDesign(wide, subjects, within, within_levels, cells, between, group_levels,
                      group_codes)


def helmert_orthonormal(n_levels: int) -> np.ndarray:
    """Orthonormal contrasts (n_levels x n_levels-1): columns have unit norm, sum to zero, are orthogonal."""
    contrasts = np.zeros((n_levels, n_levels - 1))
    for j in range(1, n_levels):
        contrasts[:j, j - 1] = 1.0
        contrasts[j, j - 1] = -j
        contrasts[:, j - 1] /= np.sqrt(j * (j + 1))
    return contrasts


def term_contrasts(level_counts: list[int], term: tuple[int, ...]) -> np.ndarray:
    """Cells x df contrast matrix of a within term (indices of its factors) by Kronecker products.

    Factors in the term contribute their orthonormal contrasts, the others the normalised mean
    (1/sqrt(k)); the empty term gives the normalised subject mean used for between effects.
    """
    matrix = np.ones((1, 1))
    for index, k in enumerate(level_counts):
        block = helmert_orthonormal(k) if index in term else np.full((k, 1), 1.0 / np.sqrt(k))
        matrix = np.kron(matrix, block)
    return matrix


def within_terms(n_factors: int) -> list[tuple[int, ...]]:
    """Within terms in R's ``terms()`` order: by order, then colexicographic (a:b, a:c, b:c, a:d...)."""
    terms = []
    for order in range(1, n_factors + 1):
        terms += sorted(itertools.combinations(range(n_factors), order), key=lambda t: t[::-1])
    return terms


def mauchly(sscp_error: np.ndarray, error_df: int, n_cells: int) -> tuple[float, float]:
    """Mauchly's W and p for an error SSCP of orthonormal contrasts, as ``car`` computes them.

    W = det(E) / (tr(E) / d)^d for the d x d error SSCP E (on n = error_df degrees of freedom);
    -n rho log W is referred to chi-square with f = d (d + 1) / 2 - 1 df plus a second-order
    term w2 (Anderson, 1958), rho = 1 - (2 d^2 + d + 2) / (6 d n). In w2, R's
    ``stats::mauchly.test`` and car write ``3 p`` with p the number of response columns, and car
    passes all K within cells, where Anderson's formula has d; K is kept to match afex (the
    difference is in the second-order term only: about 0.6 % of p for a 4-level term of a 4 x 2
    design). The test is undefined (NaN) when E is singular for lack of subjects (n < d).
    """
    d = sscp_error.shape[0]
    if d < 2 or error_df < d:
        return np.nan, np.nan
    sign, logdet = np.linalg.slogdet(sscp_error)
    log_w = (logdet if sign > 0 else -np.inf) - d * np.log(np.trace(sscp_error) / d)
    rho = 1 - (2 * d**2 + d + 2) / (6 * d * error_df)
    w2 = (d + 2) * (d - 1) * (d - 2) * (2 * d**3 + 6 * d**2 + 3 * n_cells + 2) / (288 * (error_df * d * rho) ** 2)
    z = -error_df * rho * log_w
    f = d * (d + 1) / 2 - 1
    p1, p2 = chi2_sf(z, f), chi2_sf(z, f + 4)
    return float(np.exp(log_w)), float(p1 + w2 * (p2 - p1))


def epsilons(sscp_error: np.ndarray, error_df: int) -> tuple[float, float]:
    """Greenhouse-Geisser and Huynh-Feldt (Lecoutre's correction, capped at 1) epsilon.

    The HF denominator d (n - d eps_GG) is <= 0 only with fewer error df than contrasts, where the
    estimate diverges; it is then taken as 1 (the cap).
    """
    d = sscp_error.shape[0]
    gg = np.trace(sscp_error) ** 2 / (d * np.trace(sscp_error @ sscp_error))
    denominator = d * (error_df - d * gg)
    hf = ((error_df + 1) * d * gg - 2) / denominator if denominator > 0 else 1.0
    return float(gg), float(min(1.0, hf))


def mixed_anova(data: pd.DataFrame, dv: str, subject: str, within, between: str | None = None,
                correction: str = "auto", alpha: float = 0.05) -> pd.DataFrame:
    """Mixed (split-plot) ANOVA with Type III sums of squares, matching R ``afex::aov_ez``.

    Parameters
    ----------
    data : pandas.DataFrame
        Long format: one row per subject and within cell.
    dv : str
        Column of the dependent variable (numeric, no missing values).
    subject : str
        Column identifying subjects.
    within : str or list of str
        Within-subject factors (full factorial, every subject in every cell once).
    between : str, optional
        One between-subject factor (two or more levels, unequal group sizes allowed).
    correction : {'auto', 'none', 'gg', 'hf'}
        Which p-value the ``correction`` column names for within effects with df1 > 1:
        'auto' = 'gg' where Mauchly's p < ``alpha`` (or Mauchly is undefined), else 'none'.
        All corrected values are always in the table.
    alpha : float
        Significance level of Mauchly's test under 'auto'.

    Returns
    -------
    pandas.DataFrame
        One row per effect in afex's order (between effect, then each within term followed by
        its interaction with the between factor; within terms by order, as R's ``terms``),
        named as afex (``group``, ``hcr``, ``group:hcr``, ...). Columns: ``effect``, ``ss``
        (effect sum of squares), ``df1``, ``df2``, ``F``, ``p``, ``pes`` (partial eta squared),
        ``ges`` (generalized eta squared), ``mauchly_w``, ``mauchly_p``, ``eps_gg``, ``df1_gg``,
        ``df2_gg``, ``p_gg``, ``eps_hf``, ``p_hf``, ``correction`` ('none', 'gg' or 'hf': the p
        to quote), ``ss_error``, ``apa`` (the effect as APA text with the df and p of the
        applied correction, :func:`pipeline.stats.apa.apa_anova_row`) and ``note`` (empty, or
        why the effect is not testable).
        Between effects have NaN in all sphericity columns; within effects with df1 = 1 have
        NaN Mauchly, epsilon 1 and corrected = uncorrected values.

    Notes
    -----
    Let Y be the N x K array of subjects x cells and, for a within term with d degrees of
    freedom, M the K x d orthonormal contrast matrix (Kronecker product of Helmert contrasts of
    the term's factors and normalised means 1/sqrt(k) of the others). Z = Y M. With groups g of
    n_g subjects, group means m_g (length d), weighted mean m and unweighted mean
    u = mean_g(m_g) of Z:

    * error SSCP E = sum over subjects of (z - m_g)(z - m_g)', SS_error = tr(E),
      df2 = d (N - G);
    * term: SS = |u|^2 / (G^-2 sum_g 1/n_g) (Type III: test that the unweighted mean of the
      group means is zero; = N |m|^2 for equal n), df1 = d;
    * group x term: SS = sum_g n_g |m_g - m|^2, df1 = d (G - 1), same error as the term;
    * between effect: the same with M = 1/sqrt(K) (normalised subject mean);
    * F = (SS / df1) / (SS_error / df2); pes = SS / (SS + SS_error);
      ges = SS / (SS + sum of the SS_error of all error strata), afex's default (all factors
      manipulated, none observed).

    Sphericity (d > 1), with S = E / (N - G) and n = N - G:

    * Greenhouse-Geisser epsilon = tr(S)^2 / (d tr(S^2)); df and p use eps * df1, eps * df2;
    * Huynh-Feldt epsilon with Lecoutre's correction ((n + 1) d eps_gg - 2) / (d (n - d eps_gg)),
      capped at 1 as car does for the p-value;
    * Mauchly's W = det(E) / (tr(E) / d)^d with car's chi-square approximation (see
      :func:`mauchly`).

    An effect whose error sum of squares is 0 (relative to the total sum of squares of the
    data; e.g. a measure that is 0 in every cell) has no F: its row keeps ``ss``, ``df1``,
    ``df2`` and ``ss_error``, has NaN F, p, effect sizes and sphericity values, an empty
    ``apa`` and a ``note`` saying why (``not testable: conflict_time_pct is 0 in every cell``).
    The other effects are tested as usual.

    Assumptions: normal residuals within cells (see
    :func:`pipeline.stats.normality.cell_normality`), equal covariance matrices of the
    contrasts across groups, sphericity (or a correction).

    References
    ----------
    R ``afex::aov_ez(..., type = 3)`` (afex 1.2) and ``summary(car::Anova)`` (car 3.1):
    ``tests/fixtures/anova/make_fixtures.R`` produces the reference values the tests compare
    against (agreement better than 1e-12 relative). Lecoutre, B. (1991). A correction for the
    epsilon-tilde approximate test in repeated measures designs with two or more independent
    groups. Journal of Educational Statistics, 16, 371-372.

    Examples
    --------
    >>> import pandas as pd
    >>> from pipeline.stats.anova import mixed_anova
    >>> df = pd.DataFrame({"subject": [1, 1, 2, 2, 3, 3], "ff": ["low", "high"] * 3,
    ...                    "y": [1.0, 2.0, 2.0, 4.5, 3.0, 4.0]})
    >>> res = mixed_anova(df, dv="y", subject="subject", within="ff")
    >>> print(res[["effect", "ss", "df1", "df2", "F", "p", "pes"]].round(4).to_string(index=False))
    effect    ss  df1  df2   F      p    pes
        ff 3.375    1    2 9.0 0.0955 0.8182
    """
    if correction not in CORRECTIONS:
        raise PipelineError(f"unknown correction {correction!r}", hint=f"use one of {', '.join(CORRECTIONS)}")
    design = wide_design(data, dv, subject, within, between)
    y = design.values
    n_subjects, n_cells = y.shape
    n_groups = len(design.group_levels)
    error_df = n_subjects - n_groups
    indicator = np.eye(n_groups)[design.group_codes]  # subjects x groups
    n_per_group = indicator.sum(axis=0)
    level_counts = [len(v) for v in design.within_levels.values()]

    strata = []
    for term in [(), *within_terms(len(design.within))]:
        z = y @ term_contrasts(level_counts, term)
        group_means = (indicator.T @ z) / n_per_group[:, None]
        residuals = z - indicator @ group_means
        sscp_error = residuals.T @ residuals
        weighted_mean = z.mean(axis=0)
        unweighted_mean = group_means.mean(axis=0)
        ss_term = unweighted_mean @ unweighted_mean / (np.sum(1.0 / n_per_group) / n_groups**2)
        ss_group = float(n_per_group @ ((group_means - weighted_mean) ** 2).sum(axis=1))
        name = ":".join(design.within[i] for i in term)
        strata.append((name, z.shape[1], ss_term, ss_group, sscp_error, float(np.trace(sscp_error))))

    ss_error_total = sum(stratum[-1] for stratum in strata)
    tolerance = 1e-12 * max(float(np.sum((y - y.mean()) ** 2)), np.finfo(float).tiny)
    every_error_zero = all(stratum[-1] <= tolerance for stratum in strata)
    rows = []
    for name, d, ss_term, ss_group, sscp_error, ss_error in strata:
        effects = [] if not name else [(name, d, ss_term)]
        if design.between:
            group_name = ":".join(filter(None, [design.between, name]))
            effects.append((group_name, d * (n_groups - 1), ss_group))
        note = "" if ss_error > tolerance else _untestable_note(y, dv, name or design.between, every_error_zero)
        if d > 1 and not note:
            w, p_w = mauchly(sscp_error, error_df, n_cells)
            eps_gg, eps_hf = epsilons(sscp_error, error_df)
        else:
            w = p_w = np.nan
            eps_gg = eps_hf = np.nan if (not name or note) else 1.0
        for effect, df1, ss in effects:
            df2 = d * error_df
            if note:  # F = x / 0: report the sums of squares and why nothing is tested
                f_value = pes = ges = np.nan
            else:
                f_value = (ss / df1) / (ss_error / df2)
                pes, ges = ss / (ss + ss_error), ss / (ss + ss_error_total)
            rows.append({
                "effect": effect, "ss": ss, "df1": df1, "df2": df2, "F": f_value,
                "p": f_sf(f_value, df1, df2),
                "pes": pes, "ges": ges,
                "mauchly_w": w, "mauchly_p": p_w,
                "eps_gg": eps_gg, "df1_gg": eps_gg * df1, "df2_gg": eps_gg * df2,
                "p_gg": f_sf(f_value, eps_gg * df1, eps_gg * df2),
                "eps_hf": eps_hf, "p_hf": f_sf(f_value, eps_hf * df1, eps_hf * df2),
                "correction": "none" if note else _applied_correction(correction, d, bool(name), p_w, alpha),
                "ss_error": ss_error, "note": note,
            })
    table = pd.DataFrame(rows, columns=RESULT_COLUMNS)
    from pipeline.stats.apa import apa_anova_row

    table["apa"] = [apa_anova_row(row) for row in table.to_dict("records")]
    return table


def _untestable_note(y: np.ndarray, dv: str, term: str, every_error_zero: bool) -> str:
    """Why an error stratum gives no test: the dv is constant, has no subject variance, or this term's error is 0."""
    if np.ptp(y) == 0:
        return f"not testable: {dv} is {y.flat[0]:g} in every cell"
    if every_error_zero:
        return f"not testable: {dv} does not vary between subjects within any cell (every error sum of squares is 0)"
    return (f"not testable: the error sum of squares of {term} is 0 (every subject's {term} contrasts equal "
            "its group's mean), so F is undefined")


def _applied_correction(policy: str, df_term: int, is_within: bool, mauchly_p: float, alpha: float) -> str:
    """'none' where sphericity cannot be violated (between effects, 1-df within effects)."""
    if not is_within or df_term == 1 or policy == "none":
        return "none"
    if policy == "auto":
        return "gg" if not mauchly_p >= alpha else "none"  # NaN (untestable) -> conservative GG
    return policy
