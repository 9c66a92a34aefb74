"""Normality of the dependent variable per design cell (the ANOVA's normality assumption)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.stats.diagnostic import lilliefors

from pipeline.stats.anova import wide_design

# Smallest samples for which the tests are defined.
MIN_N_SHAPIRO = 3
MIN_N_LILLIEFORS = 4


def cell_normality(data: pd.DataFrame, dv: str, subject: str, within, between: str | None = None) -> pd.DataFrame:
    """Kolmogorov-Smirnov (Lilliefors) and Shapiro-Wilk tests of normality in every cell.

    A cell is one combination of the between level (if any) and the within levels; its sample
    is the dv of the subjects in that group, one value each. The data are validated exactly as
    for :func:`pipeline.stats.anova.mixed_anova` (complete design, one numeric value per subject
    and cell), so both describe the same numbers.

    Parameters
    ----------
    data, dv, subject, within, between
        As for :func:`pipeline.stats.anova.mixed_anova`.

    Returns
    -------
    pandas.DataFrame
        One row per cell (groups slowest, then within factors in the order given, levels in
        order of first appearance or categorical order), columns: the between factor (if any),
        the within factors, ``n``, ``mean``, ``sd`` (n - 1 denominator), ``ks_d`` and ``ks_p``
        (Lilliefors-corrected Kolmogorov-Smirnov: D = max |F_n(x) - Phi((x - mean) / sd)|,
        p from statsmodels' simulated table, bounded to [0.001, 0.99]), ``sw_w`` and ``sw_p``
        (Shapiro-Wilk, scipy). The KS columns are NaN for n < 4 and the SW columns for n < 3,
        where the tests are undefined; all four are NaN for a cell whose values are constant.

    Notes
    -----
    Lilliefors (1967) corrects the Kolmogorov-Smirnov distribution for the mean and standard
    deviation being estimated from the same sample, as SPSS's "Kolmogorov-Smirnov (Lilliefors
    significance correction)" and R ``nortest::lillie.test`` do (their p-values use the
    Dallal-Wilkinson approximation, so they differ slightly from the table p here).
    Shapiro-Wilk is ``scipy.stats.shapiro`` (Royston's algorithm, as R ``shapiro.test``).

    References
    ----------
    Lilliefors, H. W. (1967). On the Kolmogorov-Smirnov test for normality with mean and
    variance unknown. JASA, 62, 399-402. Shapiro, S. S., & Wilk, M. B. (1965). Biometrika, 52,
    591-611.

    Examples
    --------
    >>> import pandas as pd
    >>> from pipeline.stats.normality import cell_normality
    >>> df = pd.DataFrame({"subject": [1, 2, 3, 4, 5] * 2, "ff": ["low"] * 5 + ["high"] * 5,
    ...                    "y": [1.0, 2.0, 2.5, 3.0, 5.0, 2.0, 2.1, 2.3, 2.2, 4.0]})
    >>> print(cell_normality(df, "y", "subject", "ff")[["ff", "n", "mean", "sw_w"]].round(3).to_string(index=False))
      ff  n  mean  sw_w
     low  5  2.70 0.956
    high  5  2.52 0.681
    """
    design = wide_design(data, dv, subject, within, between)
    rows = []
    for code, group in enumerate(design.group_levels):
        in_group = design.values[design.group_codes == code]  # subjects x cells
        n = in_group.shape[0]
        for column, cell in enumerate(design.cells):
            x = in_group[:, column]
            varies = np.ptp(x) > 0
            ks_d, ks_p = lilliefors(x, dist="norm") if n >= MIN_N_LILLIEFORS and varies else (np.nan, np.nan)
            sw_w, sw_p = stats.shapiro(x) if n >= MIN_N_SHAPIRO and varies else (np.nan, np.nan)
            labels = ({design.between: group} if design.between else {}) | dict(zip(design.within, cell))
            rows.append(labels | {
                "n": n, "mean": x.mean(), "sd": x.std(ddof=1) if n > 1 else np.nan,
                "ks_d": float(ks_d), "ks_p": float(ks_p), "sw_w": float(sw_w), "sw_p": float(sw_p),
            })
    return pd.DataFrame(rows)
