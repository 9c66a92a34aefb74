"""Stage: stats (METHOD.md section 8).

The statistics are imported on first use (pipeline._lazy), so that ``hsc --help`` does not load
scipy and statsmodels: ``mixed_anova`` (pipeline.stats.anova), ``pairwise_contrasts``,
``marginal_means`` and ``posthoc`` (pipeline.stats.posthoc), ``cell_normality``
(pipeline.stats.normality), ``apa_anova_row`` (pipeline.stats.apa) and ``adjust_pvalues``
(pipeline.stats.multitest).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    "pipeline.stats.anova": ["mixed_anova"],
    "pipeline.stats.posthoc": ["pairwise_contrasts", "marginal_means", "posthoc"],
    "pipeline.stats.normality": ["cell_normality"],
    "pipeline.stats.apa": ["apa_anova_row"],
    "pipeline.stats.multitest": ["adjust_pvalues"],
})
