"""p-value adjustment for a family of tests: Holm, Bonferroni, none (as R ``p.adjust``).

Why this module exists: it is written in numpy rather than calling
``statsmodels.stats.multitest.multipletests`` because importing that module (which imports
``scipy.stats``) is most of an ``hsc anova``'s time.

Measured 2026-12-18 on the shared 2-core AMD EPYC build machine (Python 3.11.7, load average
~6), ``hsc anova`` on ``tests/fixtures/anova/mixed_4x2_data.csv`` with ``--pairwise hcr
--pairwise "hcr|ff"``, median of 7 fresh interpreters: 1.50 s as is (fastest 1.26 s), 2.32 s
(fastest 2.08 s) with ``scipy.stats`` and ``statsmodels.stats.multitest`` imported, i.e. what
the command pays without this module and :mod:`pipeline.stats.distributions`: +0.8 s of a 1.3-1.5 s
command (issue 25 had ~0.7 s of ~1.1 s on a quieter machine). Either replacement alone
costs the same: ``statsmodels.stats.multitest`` imports ``scipy.stats`` itself.

The tests compare with both ``multipletests`` and R ``p.adjust``.
"""

from __future__ import annotations

import numpy as np

METHODS = ("holm", "bonferroni", "none")


def adjust_pvalues(p, method: str = "holm") -> np.ndarray:
    """Adjusted p-values of one family of tests; NaN entries are not part of the family.

    Parameters
    ----------
    p : array_like
        p-values of the family (NaN = not tested: left NaN and not counted in m).
    method : {'holm', 'bonferroni', 'none'}
        Holm (1979) step-down, Bonferroni, or no adjustment.

    Returns
    -------
    numpy.ndarray
        Adjusted p-values, same shape and order as ``p``.

    Notes
    -----
    With the m non-missing p-values sorted increasingly, p_(1) <= ... <= p_(m):

    * Holm: p~_(i) = min(1, max_{j <= i} (m - j + 1) p_(j)) (the running maximum keeps the
      order);
    * Bonferroni: min(1, m p).

    This is R ``p.adjust(p, method)`` (whose m also excludes NA) and
    ``statsmodels.stats.multitest.multipletests(p, method="holm")[1]``.

    References
    ----------
    Holm, S. (1979). A simple sequentially rejective multiple test procedure. Scandinavian
    Journal of Statistics, 6(2), 65-70.

    Examples
    --------
    >>> adjust_pvalues([0.01, 0.04, 0.03, 0.005]).round(3).tolist()
    [0.03, 0.06, 0.06, 0.02]
    """
    if method not in METHODS:
        from pipeline.errors import PipelineError

        raise PipelineError(f"unknown p-value adjustment {method!r}", hint=f"use one of {', '.join(METHODS)}")
    p = np.asarray(p, dtype=float)
    out = p.copy()
    tested = ~np.isnan(p)
    m = int(tested.sum())
    if method == "none" or m == 0:
        return out
    values = p[tested]
    if method == "bonferroni":
        out[tested] = np.minimum(1.0, m * values)
        return out
    order = np.argsort(values, kind="stable")
    stepped = np.maximum.accumulate((m - np.arange(m)) * values[order])
    adjusted = np.empty(m)
    adjusted[order] = np.minimum(1.0, stepped)
    out[tested] = adjusted
    return out
