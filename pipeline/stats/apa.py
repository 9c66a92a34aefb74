"""Results as APA text (American Psychological Association, Publication Manual, 7th ed., 6.36-6.46).

* :func:`apa_anova_row`: one row of :func:`pipeline.stats.anova.mixed_anova`, with the df and p
  of the sphericity correction the row applies: ``F(1.75, 52.51) = 62.94, p < .001, ηp² = .68``.
* :func:`apa_f`, :func:`apa_t`, :func:`apa_chi2`, :func:`apa_h`, :func:`apa_z`: the same for an F,
  t (contrast, t-test), chi-square (Friedman), H (Kruskal-Wallis) or z (Wilcoxon, Dunn) statistic.
* :func:`format_p`, :func:`format_df`, :func:`format_no_leading_zero`: the pieces.

Rules: statistics and non-integer df to 2 decimals, integer df as integers; p to 3 decimals
without the leading zero, ``p < .001`` below .001 and ``p > .999`` where it would round to
1.000; quantities bounded by 1 (ηp², W) without the leading zero. A NaN statistic gives ``""``
(the effect was not tested; see the table's ``note``).
"""

from __future__ import annotations

import math

__all__ = ["apa_anova_row", "apa_chi2", "apa_f", "apa_h", "apa_t", "apa_z", "format_df",
           "format_no_leading_zero", "format_p"]


def _missing(*values) -> bool:
    return any(v is None or not math.isfinite(float(v)) for v in values)


def format_no_leading_zero(value: float, decimals: int = 2) -> str:
    """``0.684 -> '.68'``, ``-0.05 -> '-.05'`` (for values that cannot exceed 1)."""
    text = f"{value:.{decimals}f}"
    return text.replace("0.", ".", 1) if text.lstrip("-").startswith("0.") else text


def format_p(p: float) -> str:
    """``'p = .044'``, ``'p < .001'`` (p < .001) or ``'p > .999'`` (p rounding to 1.000).

    Examples
    --------
    >>> [format_p(p) for p in (0.0436, 0.05, 0.00096, 1e-22, 0.9996)]
    ['p = .044', 'p = .050', 'p < .001', 'p < .001', 'p > .999']
    """
    if p < 0.001:
        return "p < .001"
    if round(p, 3) >= 1:
        return "p > .999"
    return f"p = {format_no_leading_zero(p, 3)}"


def format_df(df: float) -> str:
    """Integer df as integers (``90``), corrected df to 2 decimals (``52.51``)."""
    df = float(df)
    return str(int(round(df))) if abs(df - round(df)) < 1e-9 else f"{df:.2f}"


def apa_f(f: float, df1: float, df2: float, p: float, pes: float | None = None) -> str:
    """``F(df1, df2) = F, p[, ηp² = pes]``.

    Examples
    --------
    >>> apa_f(62.9412, 1.7504, 52.5113, 2.1e-14, 0.6774)
    'F(1.75, 52.51) = 62.94, p < .001, ηp² = .68'
    >>> apa_f(4.3, 1, 30, 0.0467, 0.1254)
    'F(1, 30) = 4.30, p = .047, ηp² = .13'
    """
    if _missing(f, df1, df2, p):
        return ""
    text = f"F({format_df(df1)}, {format_df(df2)}) = {f:.2f}, {format_p(p)}"
    if pes is not None and not _missing(pes):
        text += f", ηp² = {format_no_leading_zero(pes, 2)}"
    return text


def apa_anova_row(row) -> str:
    """An effect of :func:`pipeline.stats.anova.mixed_anova` with its applied correction's df and p.

    ``correction == 'gg'``: df1_gg, df2_gg, p_gg; ``'hf'``: eps_hf df1, eps_hf df2, p_hf;
    ``'none'``: df1, df2, p. ``row`` is a mapping (a table row or ``dict``).

    Examples
    --------
    >>> row = dict(F=62.9412, df1=3, df2=90, p=5.03e-22, pes=0.6774, correction="gg",
    ...            df1_gg=1.7504, df2_gg=52.5113, p_gg=2.1e-14, eps_hf=0.61, p_hf=1e-15)
    >>> apa_anova_row(row)
    'F(1.75, 52.51) = 62.94, p < .001, ηp² = .68'
    """
    correction = row.get("correction", "none")
    if correction == "gg":
        df1, df2, p = row["df1_gg"], row["df2_gg"], row["p_gg"]
    elif correction == "hf":
        df1, df2, p = row["eps_hf"] * row["df1"], row["eps_hf"] * row["df2"], row["p_hf"]
    else:
        df1, df2, p = row["df1"], row["df2"], row["p"]
    return apa_f(row["F"], df1, df2, p, row.get("pes"))


def apa_t(t: float, df: float, p: float) -> str:
    """``t(df) = t, p``, e.g. a contrast of :func:`pipeline.stats.posthoc.pairwise_contrasts`.

    Examples
    --------
    >>> apa_t(2.1034, 30, 0.0439)
    't(30) = 2.10, p = .044'
    """
    if _missing(t, df, p):
        return ""
    return f"t({format_df(df)}) = {t:.2f}, {format_p(p)}"


def apa_chi2(chi2: float, df: float, p: float, symbol: str = "χ²") -> str:
    """``χ²(df) = chi2, p`` (Friedman; ``symbol`` names another chi-square statistic).

    Examples
    --------
    >>> apa_chi2(7.8142, 3, 0.0500)
    'χ²(3) = 7.81, p = .050'
    """
    if _missing(chi2, df, p):
        return ""
    return f"{symbol}({format_df(df)}) = {chi2:.2f}, {format_p(p)}"


def apa_h(h: float, df: float, p: float) -> str:
    """Kruskal-Wallis ``H(df) = H, p``.

    Examples
    --------
    >>> apa_h(5.9915, 2, 0.04999)
    'H(2) = 5.99, p = .050'
    """
    return apa_chi2(h, df, p, symbol="H")


def apa_z(z: float, p: float) -> str:
    """``z = z, p`` (Wilcoxon signed-rank, Dunn).

    Examples
    --------
    >>> apa_z(-2.5412, 0.01105)
    'z = -2.54, p = .011'
    """
    if _missing(z, p):
        return ""
    return f"z = {z:.2f}, {format_p(p)}"
