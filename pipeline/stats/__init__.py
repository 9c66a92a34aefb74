"""Stage: stats (METHOD.md section 8).

``mixed_anova`` (pipeline.stats.anova) and ``cell_normality`` (pipeline.stats.normality) are
imported on first use (pipeline._lazy), so that ``hsc --help`` does not load scipy and statsmodels.
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {"pipeline.stats.anova": ["mixed_anova"], "pipeline.stats.normality": ["cell_normality"]})
