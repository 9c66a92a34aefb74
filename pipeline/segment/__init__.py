"""Stage: segment. Curve starts and the prepositioning / curve phases of each run."""

from pipeline.segment.segment import (
    META_COLUMNS,
    SEGMENT_COLUMNS,
    curves_from_curvature,
    phase_slices,
    run_segment,
    segment_run,
    segment_runs,
    time_at_station,
)

__all__ = [
    "META_COLUMNS", "SEGMENT_COLUMNS", "curves_from_curvature", "phase_slices", "run_segment",
    "segment_run", "segment_runs", "time_at_station",
]
