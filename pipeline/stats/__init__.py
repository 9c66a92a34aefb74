"""Stage: stats (METHOD.md section 8).

``mixed_anova`` (pipeline.stats.anova) and ``cell_normality`` (pipeline.stats.normality) are
imported on first use, so that ``hsc --help`` does not load scipy and statsmodels.
"""

_LAZY = {"mixed_anova": "pipeline.stats.anova", "cell_normality": "pipeline.stats.normality"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'pipeline.stats' has no attribute {name!r}")
