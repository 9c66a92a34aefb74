"""Tail probabilities and quantiles from ``scipy.special`` (no ``scipy.stats`` import).

Why this module exists: ``scipy.stats`` is slow to import and ``hsc anova`` needs only these
few functions, so they are written on the special functions that ``scipy.stats`` itself calls
(F: ``fdtrc``, Student t: ``stdtr`` / ``stdtrit``, chi-square: ``chdtrc``, normal: ``ndtr``).

Measured 2026-12-18 on the shared 2-core AMD EPYC build machine (Python 3.11.7, load average
~6), ``hsc anova`` on ``tests/fixtures/anova/mixed_4x2_data.csv`` with ``--pairwise hcr
--pairwise "hcr|ff"``, median of 7 fresh interpreters: 1.50 s as is (fastest 1.26 s), 2.32 s
(fastest 2.08 s) with ``scipy.stats`` and ``statsmodels.stats.multitest`` imported, i.e. what
the command pays without this module and :mod:`pipeline.stats.multitest`: +0.8 s of a 1.3-1.5 s
command (issue 25 had ~0.7 s of ~1.1 s on a quieter machine). Either replacement alone
costs the same: ``statsmodels.stats.multitest`` imports ``scipy.stats`` itself.

All accept non-integer degrees of freedom (corrected df) and return NaN for NaN input. Tests
compare each with its ``scipy.stats`` counterpart.
"""

from __future__ import annotations

import numpy as np
from scipy import special


def f_sf(f, df1, df2):
    """P(F > f) for the F distribution with (df1, df2) degrees of freedom (``stats.f.sf``)."""
    return special.fdtrc(df1, df2, f)


def chi2_sf(x, df):
    """P(X > x) for the chi-square distribution (``stats.chi2.sf``)."""
    return special.chdtrc(df, x)


def t_two_sided_p(t, df):
    """Two-sided p-value of a t statistic, 2 P(T > |t|) (``2 * stats.t.sf(abs(t), df)``)."""
    return 2.0 * special.stdtr(df, -np.abs(t))


def t_quantile(q, df):
    """Quantile of Student's t distribution (``stats.t.ppf``)."""
    return special.stdtrit(df, q)


def normal_two_sided_p(z):
    """Two-sided p-value of a standard normal statistic, 2 P(Z > |z|) (``2 * stats.norm.sf(abs(z))``)."""
    return 2.0 * special.ndtr(-np.abs(z))
