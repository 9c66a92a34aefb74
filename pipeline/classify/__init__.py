"""Stage: classify. Rule-based 7-class trajectory classification and driver summaries.

Public names are imported on first use (pipeline._lazy).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.classify.rules': ['CLASS_NAMES', 'CurveClass', 'band_states', 'classify_columns', 'classify_curve', 'classify_run', 'off_road_limit_m'],
    'pipeline.classify.drivers': ['consistency_by_group', 'dominant_class', 'driver_classes', 'driver_labels', 'reclassification', 'reclassification_by_driver'],
})
