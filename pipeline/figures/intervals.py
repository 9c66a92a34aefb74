"""Error bars of repeated-measures figures: within-subject confidence intervals.

A between-subject interval (SD over participants) hides what a within-subject test sees: the
differences between the conditions of the same participant. The Cousineau-Morey interval
removes each participant's overall level before taking the spread, so that its error bars
show the variability the repeated-measures ANOVA tests.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError

CI_COLUMNS = ["n", "mean", "sd_normalised", "se", "ci_low", "ci_high", "ci_half_width"]


def within_subject_ci(data: pd.DataFrame, dv: str, subject: str, within: Sequence[str],
                      between: str | None = None, confidence: float = 0.95) -> pd.DataFrame:
    """Mean and within-subject confidence interval per cell (Cousineau 2005, Morey 2008).

    Within each level of ``between`` (each group separately) every value is normalised by
    removing its participant's mean over the K within cells and adding the group's grand mean:

    .. math:: y'_{ij} = y_{ij} - \\bar y_{i\\cdot} + \\bar y_{\\cdot\\cdot}

    Per cell j with n participants the standard error of the normalised values is corrected
    for the K - 1 degrees of freedom the normalisation removes (Morey 2008), and the interval
    is Student's t around the (unchanged) cell mean:

    .. math:: SE_j = \\sqrt{\\tfrac{K}{K-1}}\\; \\frac{s(y'_{\\cdot j})}{\\sqrt n}, \\qquad
              CI_j = \\bar y_{\\cdot j} \\pm t_{(1+c)/2,\\, n-1}\\, SE_j

    Only participants with one value in every within cell enter (as in the mixed ANOVA);
    ``n`` counts them. This is R's ``Rmisc::summarySEwithin`` (Hope 2013).

    Parameters
    ----------
    data : long table, one row per participant x within cell (x between level).
    dv : column of the values.
    subject : column naming the participant.
    within : columns of the within factors (K = the number of their level combinations present).
    between : column of the between factor (normalised separately per level), or None.
    confidence : coverage of the interval (0.95).

    Returns
    -------
    DataFrame with ``between`` (if given), the ``within`` columns and :data:`CI_COLUMNS`,
    one row per cell, in the order the cells first appear.

    References
    ----------
    Cousineau, D. (2005). Confidence intervals in within-subject designs: a simpler solution to
    Loftus and Masson's method. Tutorials in Quantitative Methods for Psychology 1, 42-45.
    Morey, R. D. (2008). Confidence intervals from normalized data: a correction to Cousineau
    (2005). Tutorials in Quantitative Methods for Psychology 4, 61-64.

    Examples
    --------
    >>> d = pd.DataFrame({"p": [1, 1, 2, 2, 3, 3], "c": ["a", "b"] * 3, "y": [1.0, 2.0, 2.0, 4.0, 3.0, 3.0]})
    >>> ci = within_subject_ci(d, "y", "p", ["c"])
    >>> ci[["c", "n", "mean"]].to_dict("list")
    {'c': ['a', 'b'], 'n': [3, 3], 'mean': [2.0, 3.0]}
    >>> round(float(ci["ci_half_width"].iloc[0]), 4)
    1.7566
    """
    from scipy.special import stdtrit  # t quantile; scipy.stats costs a second to import

    within = list(within)
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    for col in [dv, subject, *within, *([between] if between else [])]:
        if col not in data.columns:
            raise PipelineError("column not found for the within-subject interval", column=col,
                                hint=f"the table has {list(data.columns)}")
    keys = ([between] if between else []) + within
    frame = data[[subject, *keys, dv]].copy()
    frame[dv] = pd.to_numeric(frame[dv], errors="coerce")
    frame = frame[np.isfinite(frame[dv].to_numpy(float))]
    parts = []
    group_iter = frame.groupby(between, sort=False, dropna=False) if between else [(None, frame)]
    for _, part in group_iter:
        cells = part[within].drop_duplicates()
        k = len(cells)
        if k < 2:
            raise PipelineError(f"a within-subject interval needs at least 2 within cells, got {k}",
                                column=",".join(within))
        # complete participants only: one value in each of the K cells
        counts = part.groupby(subject, sort=False).size()
        cells_per_subject = part.drop_duplicates([subject, *within]).groupby(subject, sort=False).size()
        complete = counts.index[(counts == k) & (cells_per_subject.reindex(counts.index) == k)]
        part = part[part[subject].isin(complete)]
        if part.empty:
            continue
        subject_mean = part.groupby(subject, sort=False)[dv].transform("mean")
        normalised = part[dv] - subject_mean + part[dv].mean()
        part = part.assign(_norm=normalised)
        g = part.groupby(keys, sort=False, dropna=False)
        summary = g.agg(n=(dv, "size"), mean=(dv, "mean"), sd_normalised=("_norm", lambda v: v.std(ddof=1)))
        summary = summary.reset_index()
        n = summary["n"].to_numpy(float)
        se = np.sqrt(k / (k - 1)) * summary["sd_normalised"].to_numpy(float) / np.sqrt(n)
        with np.errstate(invalid="ignore"):
            t = np.where(n > 1, stdtrit(np.maximum(n - 1, 1), (1 + confidence) / 2), np.nan)
        half = t * se
        summary["se"] = se
        summary["ci_low"] = summary["mean"] - half
        summary["ci_high"] = summary["mean"] + half
        summary["ci_half_width"] = half
        parts.append(summary)
    if not parts:
        return pd.DataFrame(columns=keys + CI_COLUMNS)
    out = pd.concat(parts, ignore_index=True)
    out["n"] = out["n"].astype(int)
    return out[keys + CI_COLUMNS]
