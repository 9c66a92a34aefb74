"""Stage: metrics -- torque, conflict and driving metrics per curve and phase (METHOD.md section 7).

The public names are loaded on first use (PEP 562) so that importing the stage's CLI module,
which ``hsc --help`` does, does not import pandas and scipy.
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.metrics.conflict': ['DEFINITIONS', 'thesis_conflict_mask', 'conflict_summary', 'phase_conflict'],
    'pipeline.metrics.phase_metrics': ['METRIC_COLUMNS'],
    'pipeline.metrics.batch': ['curve_metrics'],
    'pipeline.metrics.layout': ['curve_windows'],
    'pipeline.metrics.driving': ['steering_reversal_rate', 'steering_reversal_rates', 'frenet_kinematics', 'time_to_line_crossing', 'sd_lateral_position'],
    'pipeline.metrics.aggregate': ['aggregate_conditions'],
    'pipeline.metrics.tables': ['run_metrics'],
})
