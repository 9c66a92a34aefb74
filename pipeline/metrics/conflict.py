"""Conflict between driver and controller torque (METHOD.md section 7).

Thesis definition: a sample is in conflict when driver and controller push the wheel in
opposite directions and the driver's torque is large enough to be felt,

    O(t) = 1  if  T_dr(t) * T_hsc(t) < 0  and  |T_dr(t)| > w * max_window |T_hsc|,

with w = 0.1 (a Weber fraction) and the maximum taken over the analysed window (a curve's
prepositioning + curve phase). Conflict time [%] = 100 * mean(O) over a phase; conflict torque
[Nm] = mean |T_hsc - T_dr| over the conflict samples (0 when there are none), reported beside
the mean over all samples of the phase.
"""

from __future__ import annotations

import numpy as np


def thesis_conflict_mask(
    torque_driver: np.ndarray,
    torque_hsc: np.ndarray,
    weber_fraction: float = 0.1,
    window_max_hsc: float | None = None,
) -> np.ndarray:
    """Boolean conflict indicator O(t) of the thesis definition.

    ``window_max_hsc`` is max|T_hsc| over the analysed window; by default the max over the
    given samples.
    """
    td = np.asarray(torque_driver, dtype=float)
    th = np.asarray(torque_hsc, dtype=float)
    if window_max_hsc is None:
        window_max_hsc = float(np.max(np.abs(th))) if th.size else 0.0
    return (td * th < 0) & (np.abs(td) > weber_fraction * window_max_hsc)


def conflict_summary(mask: np.ndarray, torque_driver: np.ndarray, torque_hsc: np.ndarray) -> dict[str, float]:
    """Conflict time [%], conflict torque over conflict samples and over all samples [Nm]."""
    mask = np.asarray(mask, dtype=bool)
    diff = np.abs(np.asarray(torque_hsc, dtype=float) - np.asarray(torque_driver, dtype=float))
    n = mask.size
    return {
        "conflict_time_pct": 100.0 * float(mask.mean()) if n else float("nan"),
        "conflict_torque_nm": float(diff[mask].mean()) if mask.any() else 0.0,
        "conflict_torque_all_nm": float(diff.mean()) if n else float("nan"),
    }
