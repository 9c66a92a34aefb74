"""Pairwise comparisons and estimated marginal means after a mixed ANOVA, as R emmeans on afex.

Same designs as :func:`pipeline.stats.anova.mixed_anova` (any within factors x at most one
between factor, unequal groups). The numbers are those of ``emmeans(aov_ez(...), ~ A | B)`` and
``pairs(..., adjust = "holm")`` with afex's default multivariate model: every estimate is a
linear combination of the group x cell means, and its variance uses the pooled within-group
covariance of the cells on N - G degrees of freedom (METHOD.md section 8).

* :func:`pairwise_contrasts`: every pair of levels of a factor, overall or at each level of a
  second factor, with Holm, Bonferroni or no adjustment.
* :func:`marginal_means`: the marginal mean of each level with SE and confidence interval.
* :func:`posthoc`: both from one validation of the data (what ``hsc anova --pairwise`` calls).

A SPEC is ``"A"`` (levels of A, averaged over every other factor) or ``"A|B"`` (levels of A at
each level of B, averaged over the others); A and B are any within or the between factor.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.stats.anova import WideDesign, wide_design
from pipeline.stats.distributions import t_quantile, t_two_sided_p
from pipeline.stats.multitest import METHODS, adjust_pvalues

PAIRWISE_COLUMNS = ["spec", "by", "level_a", "level_b", "estimate", "se", "df", "t", "p", "p_adj"]
EMMEANS_COLUMNS = ["spec", "by", "level", "emmean", "se", "df", "ci_low", "ci_high"]

__all__ = ["EMMEANS_COLUMNS", "PAIRWISE_COLUMNS", "Spec", "marginal_means", "pairwise_contrasts",
           "parse_spec", "posthoc"]


@dataclass(frozen=True)
class Spec:
    """A parsed SPEC: ``factor`` compared (or averaged) at each level of ``by`` (None = overall)."""

    text: str
    factor: str
    by: str | None


def parse_spec(spec: str, within, between: str | None = None) -> Spec:
    """Parse ``"A"`` or ``"A|B"`` and check A and B against the design's factors.

    >>> parse_spec("hcr|ff", ["hcr", "ff"], "group")
    Spec(text='hcr|ff', factor='hcr', by='ff')
    """
    within = [within] if isinstance(within, str) else list(within)
    factors = within + ([between] if between else [])
    parts = [part.strip() for part in str(spec).split("|")]
    text = "|".join(parts)
    if len(parts) > 2 or not all(parts):
        raise PipelineError(f"pairwise spec {spec!r} is not 'A' or 'A|B'",
                            hint=f"name one factor, or two separated by '|', of: {', '.join(factors)}")
    for name in parts:
        if name not in factors:
            raise PipelineError(
                f"pairwise spec {spec!r}: {name!r} is not a factor of this design "
                f"(within: {', '.join(within)}; between: {between or 'none'})",
                hint="use the within and between factor names of the ANOVA")
    if len(parts) == 2 and parts[0] == parts[1]:
        raise PipelineError(f"pairwise spec {spec!r} names the same factor twice", hint="use 'A|B' with A != B")
    return Spec(text, parts[0], parts[1] if len(parts) == 2 else None)


def _level_text(value) -> str:
    """A level as written in the tables (``np.float64(0.5)`` -> ``'0.5'``, ``1.0`` -> ``'1'``)."""
    from pipeline.experiment import level_text

    return level_text(value.item() if isinstance(value, np.generic) else value)


class _Model:
    """Group x cell means, pooled within-group covariance and group sizes of a WideDesign."""

    def __init__(self, design: WideDesign):
        y = design.values
        self.design = design
        self.n_groups = len(design.group_levels)
        indicator = np.eye(self.n_groups)[design.group_codes]
        self.n_per_group = indicator.sum(axis=0)
        self.cell_means = (indicator.T @ y) / self.n_per_group[:, None]  # G x K
        residuals = y - indicator @ self.cell_means
        self.df = len(y) - self.n_groups
        self.covariance = residuals.T @ residuals / self.df  # K x K, the mlm's residual covariance
        counts = [len(v) for v in design.within_levels.values()]
        self.cell_codes = np.array(list(itertools.product(*[range(k) for k in counts]))).reshape(-1, len(counts))

    def levels(self, factor: str) -> list:
        d = self.design
        return d.group_levels if factor == d.between else d.within_levels[factor]

    def weights(self, fixed: dict[str, int]) -> np.ndarray:
        """G x K weights of the marginal mean at the given level indices (equal weights elsewhere)."""
        d = self.design
        mask = np.ones(len(self.cell_codes), dtype=bool)
        for factor, index in fixed.items():
            if factor != d.between:
                mask &= self.cell_codes[:, d.within.index(factor)] == index
        cell_weights = mask / mask.sum()
        if d.between in fixed:
            group_weights = np.eye(self.n_groups)[fixed[d.between]]
        else:
            group_weights = np.full(self.n_groups, 1.0 / self.n_groups)
        return np.outer(group_weights, cell_weights)

    def estimate(self, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Estimates sum(L * M) and SEs sqrt(sum_g L_g S L_g' / n_g) of a stack (P x G x K) of weights."""
        estimate = np.einsum("pgk,gk->p", weights, self.cell_means)
        per_group = np.einsum("pgk,kl,pgl->pg", weights, self.covariance, weights)
        return estimate, np.sqrt(np.maximum(per_group @ (1.0 / self.n_per_group), 0.0))

    def grid(self, spec: Spec):
        """(by text, level texts, P x G x K weights) for each level of ``spec.by`` (one block without)."""
        levels = self.levels(spec.factor)
        by_levels = self.levels(spec.by) if spec.by else [None]
        for b, by_level in enumerate(by_levels):
            fixed = {} if spec.by is None else {spec.by: b}
            weights = np.stack([self.weights({**fixed, spec.factor: i}) for i in range(len(levels))])
            by_text = "" if spec.by is None else f"{spec.by}={_level_text(by_level)}"
            yield by_text, [_level_text(v) for v in levels], weights


def _check(padjust: str, ci: float) -> None:
    if padjust not in METHODS:
        raise PipelineError(f"unknown p-value adjustment {padjust!r}", hint=f"use one of {', '.join(METHODS)}")
    if not 0 < ci < 1:
        raise PipelineError(f"confidence level must be between 0 and 1 (got {ci})")


def _specs(specs, design: WideDesign) -> list[Spec]:
    if specs is None:
        specs = design.within + ([design.between] if design.between else [])
    specs = [specs] if isinstance(specs, str) else list(specs)
    return [parse_spec(s, design.within, design.between) for s in specs]


def _pairwise_rows(model: _Model, spec: Spec, padjust: str) -> list[dict]:
    rows = []
    for by_text, levels, weights in model.grid(spec):
        pairs = list(itertools.combinations(range(len(levels)), 2))
        contrasts = np.stack([weights[i] - weights[j] for i, j in pairs])
        estimate, se = model.estimate(contrasts)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(se > 0, estimate / se, np.nan)
        p = t_two_sided_p(t, model.df)
        p_adj = adjust_pvalues(p, padjust)  # each spec and each `by` level is one family
        for (i, j), e, s, tv, pv, pa in zip(pairs, estimate, se, t, p, p_adj):
            rows.append(dict(spec=spec.text, by=by_text, level_a=levels[i], level_b=levels[j], estimate=e, se=s,
                             df=model.df, t=tv, p=pv, p_adj=pa))
    return rows


def _means_rows(model: _Model, spec: Spec, ci: float) -> list[dict]:
    rows = []
    half_width = t_quantile(0.5 + ci / 2, model.df)
    for by_text, levels, weights in model.grid(spec):
        mean, se = model.estimate(weights)
        for level, m, s in zip(levels, mean, se):
            rows.append(dict(spec=spec.text, by=by_text, level=level, emmean=m, se=s, df=model.df,
                             ci_low=m - half_width * s, ci_high=m + half_width * s))
    return rows


def posthoc(data: pd.DataFrame, dv: str, subject: str, within, between: str | None = None, specs=None,
            padjust: str = "holm", ci: float = 0.95) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Pairwise comparisons and marginal means of ``specs`` from one validation of ``data``.

    Returns ``(pairwise, emmeans)``, the tables of :func:`pairwise_contrasts` and
    :func:`marginal_means`; arguments as there.
    """
    _check(padjust, ci)
    design = wide_design(data, dv, subject, within, between)
    model, parsed = _Model(design), _specs(specs, design)
    pairwise = [row for spec in parsed for row in _pairwise_rows(model, spec, padjust)]
    means = [row for spec in parsed for row in _means_rows(model, spec, ci)]
    return pd.DataFrame(pairwise, columns=PAIRWISE_COLUMNS), pd.DataFrame(means, columns=EMMEANS_COLUMNS)


def pairwise_contrasts(data: pd.DataFrame, dv: str, subject: str, within, between: str | None = None,
                       specs=None, padjust: str = "holm") -> pd.DataFrame:
    """Pairwise comparisons of marginal means (t-tests on the multivariate model), as R emmeans.

    Parameters
    ----------
    data : pandas.DataFrame
        Long format, one row per subject and within cell (validated as for
        :func:`pipeline.stats.anova.mixed_anova`).
    dv, subject, within, between :
        As :func:`pipeline.stats.anova.mixed_anova`.
    specs : str or list of str, optional
        ``"A"`` or ``"A|B"`` (A compared at each level of B), A and B any within or the between
        factor. Default: every factor's main comparisons.
    padjust : {'holm', 'bonferroni', 'none'}
        p-value adjustment. Each spec, and each level of its ``by`` factor, is its own family
        (as emmeans).

    Returns
    -------
    pandas.DataFrame
        One row per pair, pairs in the order of the levels ((1, 2), (1, 3), ..., (2, 3), ...),
        specs in the order given: ``spec``, ``by`` (``'ff=0.5'``, empty for a main
        comparison), ``level_a``, ``level_b``, ``estimate`` (level_a - level_b), ``se``, ``df``,
        ``t``, ``p`` (two-sided, unadjusted), ``p_adj``. Where the SE is 0 (no error variance)
        t and p are NaN and the pair is not counted in its family.

    Notes
    -----
    Let y_i be subject i's K cell means, G the groups with n_g subjects, N = sum n_g, M the
    G x K group x cell means and S = sum_i (y_i - M_g(i))(y_i - M_g(i))' / (N - G) the pooled
    within-group covariance. A marginal mean is sum_g v_g w' M_g with cell weights w (1 / count
    over the cells at the fixed within levels, 0 elsewhere) and group weights v (1/G, or 1 at
    a fixed group); a contrast is the difference of two, i.e. weights L_g = v_a,g w_a - v_b,g w_b,
    and

    .. math::

        \\hat\\theta = \\sum_g L_g' M_g, \\qquad
        SE^2 = \\sum_g \\frac{L_g' S L_g}{n_g}, \\qquad df = N - G, \\qquad t = \\hat\\theta / SE.

    For a within-factor contrast c this is the issue's form: z_i = c' y_i, estimate
    = (1/G) sum_g mean_g(z), SE = sqrt(s_z^2 G^-2 sum_g 1/n_g) with s_z^2 the pooled
    within-group variance of z; at one group (``A|group``) SE = sqrt(s_z^2 / n_g); between
    groups a and b (z_i = the subject's mean over the cells averaged) SE = sqrt(s_z^2 (1/n_a +
    1/n_b)). Groups are weighted equally whatever their size (emmeans' default "equal"
    weights, the Type III hypotheses of the ANOVA). p = 2 P(T_df > |t|), then Holm (1979) or
    Bonferroni within the family.

    References
    ----------
    R ``emmeans`` 1.8 (Lenth) on ``afex::aov_ez`` with ``emmeans(fit, ~ A | B)`` and
    ``pairs(..., adjust = "holm")``; afex's default ``emmeans_model = "multivariate"``.
    ``tests/fixtures/anova/make_fixtures.R`` writes the reference values (5 designs; the tests
    require 1e-6 agreement on estimate, SE, df, t and adjusted p).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"subject": [1, 1, 2, 2, 3, 3, 4, 4], "ff": ["low", "high"] * 4,
    ...                    "group": ["a"] * 4 + ["b"] * 4, "y": [1.0, 2.0, 2.0, 4.5, 3.0, 4.0, 2.0, 2.5]})
    >>> res = pairwise_contrasts(df, "y", "subject", "ff", "group", specs=["ff", "ff|group"])
    >>> print(res.round(4).to_string(index=False))
        spec      by level_a level_b  estimate     se  df       t      p  p_adj
          ff             low    high     -1.25 0.3953   2 -3.1623 0.0871 0.0871
    ff|group group=a     low    high     -1.75 0.5590   2 -3.1305 0.0887 0.0887
    ff|group group=b     low    high     -0.75 0.5590   2 -1.3416 0.3118 0.3118
    """
    return posthoc(data, dv, subject, within, between, specs, padjust)[0]


def marginal_means(data: pd.DataFrame, dv: str, subject: str, within, between: str | None = None,
                   specs=None, ci: float = 0.95) -> pd.DataFrame:
    """Estimated marginal means with SE and t confidence interval, as R emmeans on afex.

    Parameters
    ----------
    data, dv, subject, within, between, specs :
        As :func:`pairwise_contrasts`.
    ci : float
        Confidence level of the interval (default 0.95).

    Returns
    -------
    pandas.DataFrame
        One row per level (per ``by`` level): ``spec``, ``by``, ``level``, ``emmean``, ``se``,
        ``df`` (N - G), ``ci_low``, ``ci_high``.

    Notes
    -----
    emmean = sum_g v_g w' M_g, SE = sqrt(sum_g v_g^2 w' S w / n_g) (weights and S as in
    :func:`pairwise_contrasts`): the mean over the cells of the level, each group weighted
    equally; CI = emmean -+ t_{(1+ci)/2, N-G} SE, unadjusted (as ``summary(emmeans(...))``).

    References
    ----------
    R ``emmeans`` (see :func:`pairwise_contrasts`).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"subject": [1, 1, 2, 2, 3, 3], "ff": ["low", "high"] * 3,
    ...                    "y": [1.0, 2.0, 2.0, 4.5, 3.0, 4.0]})
    >>> print(marginal_means(df, "y", "subject", "ff").round(4).to_string(index=False))
    spec by level  emmean     se  df  ci_low  ci_high
      ff      low     2.0 0.5774   2 -0.4841   4.4841
      ff     high     3.5 0.7638   2  0.2138   6.7862
    """
    return posthoc(data, dv, subject, within, between, specs, ci=ci)[1]
