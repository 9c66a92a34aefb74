"""Stage: segment. Curve starts and the prepositioning / curve phases of each run.

Public names are imported on first use (pipeline._lazy).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.road.curves': ['curves_from_curvature'],
    'pipeline.segment.curves': ['SEGMENT_COLUMNS', 'phase_slices', 'run_segment', 'segment_columns', 'segment_run', 'segment_runs', 'time_at_station'],
})
