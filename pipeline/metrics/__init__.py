"""Stage: metrics -- torque, conflict and driving metrics per curve and phase (METHOD.md section 7).

The public names are loaded on first use (PEP 562) so that importing the stage's CLI module,
which ``hsc --help`` does, does not import pandas and scipy.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DEFINITIONS": "pipeline.metrics.conflict",
    "thesis_conflict_mask": "pipeline.metrics.conflict",
    "conflict_summary": "pipeline.metrics.conflict",
    "phase_conflict": "pipeline.metrics.conflict",
    "METRIC_COLUMNS": "pipeline.metrics.curves",
    "curve_metrics": "pipeline.metrics.curves",
    "curve_windows": "pipeline.metrics.curves",
    "steering_reversal_rate": "pipeline.metrics.driving",
    "steering_reversal_rates": "pipeline.metrics.driving",
    "frenet_kinematics": "pipeline.metrics.driving",
    "time_to_line_crossing": "pipeline.metrics.driving",
    "sd_lateral_position": "pipeline.metrics.driving",
    "aggregate_conditions": "pipeline.metrics.aggregate",
    "run_metrics": "pipeline.metrics.stage",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'pipeline.metrics' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
