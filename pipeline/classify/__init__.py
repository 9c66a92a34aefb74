"""Stage: classify. Rule-based 7-class trajectory classification and driver summaries."""

from pipeline.classify.classify import (
    CLASS_NAMES,
    CurveClass,
    band_states,
    classify_curve,
    classify_run,
    off_road_limit_m,
)
from pipeline.classify.drivers import (
    consistency_by_group,
    dominant_class,
    driver_classes,
    driver_labels,
    reclassification,
    reclassification_by_driver,
)

__all__ = [
    "CLASS_NAMES", "CurveClass", "band_states", "classify_curve", "classify_run", "consistency_by_group",
    "dominant_class", "driver_classes", "driver_labels", "off_road_limit_m", "reclassification",
    "reclassification_by_driver",
]
