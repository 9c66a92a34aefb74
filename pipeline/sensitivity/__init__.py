"""Stage: sensitivity -- the headline quantities under each alternative analysis reading (docs/sensitivity.md).

Public names are imported on first use (pipeline._lazy).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.sensitivity.headline': ['class_quantities', 'condition_quantities', 'gain_change', 'ff_change', 'compare'],
    'pipeline.sensitivity.readings': ['Reading', 'plan', 'sensitivity_table', 'largest_changes'],
})
