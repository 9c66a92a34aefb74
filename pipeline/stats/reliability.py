"""Internal consistency of questionnaire scales (METHOD.md section 8)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["cronbach_alpha"]


def cronbach_alpha(items: pd.DataFrame, ci: float = 0.95) -> dict:
    """Cronbach's alpha of a scale, on complete item sets only.

    Parameters
    ----------
    items : :py:class:`pandas.DataFrame`
        Wide format: one row per respondent, one numeric column per item of the scale.
        Respondents with any missing item are dropped (listwise deletion, as R
        ``psych::alpha(use = "complete.obs")``); their number is reported.
    ci : float
        Confidence level of the Feldt interval.

    Returns
    -------
    stats : dict
        ``alpha``; ``ci_low``, ``ci_high`` (Feldt et al. 1987); ``n`` (complete respondents
        used), ``n_excluded`` (respondents with a missing item), ``k`` (items) and ``note`` (why
        alpha is NaN, if it is: fewer than 2 complete respondents, or zero variance of the sum
        score).

    Notes
    -----
    With k items, item variances s_i^2 and the variance s_X^2 of the sum score (all with n - 1
    in the denominator):

    .. math:: \\alpha = \\frac{k}{k - 1} \\left(1 - \\frac{\\sum_i s_i^2}{s_X^2}\\right)

    Computed by :py:func:`pingouin.cronbach_alpha` on the complete rows (pingouin's listwise
    option takes its interval's n from the rows before deletion, so rows are dropped here
    first). Alpha is not bounded below: negative values mean the items covary negatively.

    References
    ----------
    Cronbach, L. J. (1951). Coefficient alpha and the internal structure of tests.
    Psychometrika, 16(3), 297-334.
    Feldt, L. S., Woodruff, D. J., & Salih, F. A. (1987). Statistical inference for coefficient
    alpha. Applied Psychological Measurement, 11(1), 93-103.

    Examples
    --------
    >>> import pandas as pd
    >>> items = pd.DataFrame({"q1": [1, 2, 3, 4], "q2": [2, 2, 3, 5], "q3": [1, 3, 3, None]})
    >>> res = cronbach_alpha(items)
    >>> round(res["alpha"], 4), res["n"], res["n_excluded"]
    (0.8684, 3, 1)
    """
    import pingouin

    numeric = items.apply(pd.to_numeric, errors="raise").astype(float)
    complete = numeric.dropna(axis=0, how="any")
    n, k = complete.shape
    if k < 2:
        raise ValueError(f"cronbach_alpha needs at least two items, got {k}")
    result = {
        "alpha": math.nan,
        "ci_low": math.nan,
        "ci_high": math.nan,
        "n": int(n),
        "n_excluded": int(len(numeric) - n),
        "k": int(k),
        "note": "",
    }
    if n < 2:
        result["note"] = f"{n} complete respondent(s); at least 2 needed"
        return result
    if not np.var(complete.sum(axis=1).to_numpy(), ddof=1) > 0:
        result["note"] = "the sum score does not vary"
        return result
    alpha, (low, high) = pingouin.cronbach_alpha(data=complete, ci=ci)
    result.update(alpha=float(alpha), ci_low=float(low), ci_high=float(high))
    return result
