"""Per-phase metric formulas of a curve (METHOD.md section 7; docs/metrics.md).

What each column of the curve table is: its name and description, the channels read, and
the formulas that are more than one reduction over a phase's samples -- steering reversal
rate and steering entropy per phase, the entropy's alpha from a whole run, the conflict
columns of every definition per phase (:func:`conflict_tables`) and a run's per-sample
conflict indicator. The layouts they read come from :mod:`pipeline.metrics.layout`; the
batch that computes every column of many runs at once is :mod:`pipeline.metrics.batch`.

Day-1 (manual) runs have no controller: their HSC-torque columns (``hsc_torque_nm``,
``feedback_torque_nm``, ``feedforward_torque_nm``) and all conflict columns are NaN, by design;
their driver-torque and driving metrics are computed as on day 2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.conflict import DEFINITIONS, ConflictParams, WindowTorques, conflict_columns, get_definition
from pipeline.metrics.driving import (
    entropy_alpha,
    steering_entropies,
    steering_prediction_errors,
    steering_reversal_rates,
    windowed_reversal_rates,
)
from pipeline.metrics.layout import FlatWindowTorques, PhaseSamples, _stacked_phase, curve_windows, window_torques
from pipeline.schema import median_time_step_s

PHASES = ("prepositioning", "curve")

#: Metric columns of the curve table, in order.
TORQUE_COLUMNS = ["driver_torque_nm", "hsc_torque_nm", "feedback_torque_nm", "feedforward_torque_nm"]
CONFLICT_COLUMNS = ["conflict_time_pct", "conflict_torque_nm", "conflict_torque_all_nm"]
DRIVING_COLUMNS = ["srr_per_min", "tlc_min_s", "sdlp_m", "lat_acc_max_mps2", "lane_exceedances", "lane_exceedance_s",
                   "steering_entropy"]
METRIC_COLUMNS = TORQUE_COLUMNS + CONFLICT_COLUMNS + DRIVING_COLUMNS
#: What each metric column holds, for tables and the report (docs/metrics.md has the formulas).
COLUMN_DESCRIPTIONS = {
    "driver_torque_nm": "mean |T_driver| over the phase [Nm]",
    "hsc_torque_nm": "mean |T_hsc| over the phase [Nm]",
    "feedback_torque_nm": "mean |T_fb| over the phase [Nm]",
    "feedforward_torque_nm": "mean |T_ff| over the phase [Nm]",
    "conflict_time_pct": "conflict time: share of the phase's samples in conflict [%]",
    "conflict_torque_nm": "conflict torque: |T_opp - T_driver| over the conflict samples (metrics.conflict_torque) [Nm]",
    "conflict_torque_all_nm": "mean |T_opp - T_driver| over all samples of the phase, in conflict or not: not a conflict measure [Nm]",
    "srr_per_min": "steering reversal rate (metrics.srr_window) [1/min]",
    "tlc_min_s": "minimum time to line crossing [s]",
    "sdlp_m": "standard deviation of lateral position [m]",
    "lat_acc_max_mps2": "peak |lateral acceleration| [m/s^2]",
    "lane_exceedances": "number of lane exceedances (|lateral| > lane_width/2 - car_width/2)",
    "lane_exceedance_s": "total duration of the lane exceedances [s]",
    "steering_entropy": "steering entropy (Nakayama et al. 1999; alpha from metrics.entropy_baseline) [-]",
}

_TORQUE_CHANNELS = {"driver_torque_nm": "torque_driver", "hsc_torque_nm": "torque_hsc",
                    "feedback_torque_nm": "torque_fb", "feedforward_torque_nm": "torque_ff"}
_NEEDED = ("t", "station", "lateral", "curvature", "steer", "torque_driver")
#: The controller's torques: on haptic runs only.
CONTROLLER_CHANNELS = ("torque_hsc", "torque_ff", "torque_fb")
#: Every channel the metrics read.
CHANNELS_USED = (*_NEEDED, *CONTROLLER_CHANNELS)


def _phase_reversal_rates(steer_deg: np.ndarray, start: np.ndarray, length: np.ndarray, fs_hz: float, gap_deg: float,
                          cutoff_hz: float, srr_window: str = "window") -> np.ndarray:
    """SRR of each curve's phase (``metrics.srr_window``).

    ``whole_run``: reversals of the whole run's filtered signal, counted in the phase where they
    complete (:func:`~pipeline.metrics.driving.windowed_reversal_rates`). ``window``: each phase
    filtered and walked alone (the reference MATLAB code); phases of equal length are filtered
    together (one filtfilt).
    """
    if srr_window == "whole_run":
        return windowed_reversal_rates(steer_deg, fs_hz, start, length, gap_deg, cutoff_hz)
    if srr_window != "window":
        raise PipelineError(f"unknown srr window {srr_window!r}", column="metrics.srr_window", hint="use whole_run or window")
    out = np.full(len(start), np.nan)
    for n in np.unique(length):
        if n < 2:
            continue
        rows = np.flatnonzero(length == n)
        out[rows] = steering_reversal_rates(_stacked_phase(steer_deg, start, length, rows), fs_hz, gap_deg, cutoff_hz)
    return out


def _phase_entropies(steer_deg: np.ndarray, start: np.ndarray, length: np.ndarray, fs_hz: float, alpha: float,
                     interval_s: float) -> np.ndarray:
    """Steering entropy of each curve's phase (resampled from the phase's first sample)."""
    out = np.full(len(start), np.nan)
    for n in np.unique(length):
        if n < 2:
            continue
        rows = np.flatnonzero(length == n)
        errors = steering_prediction_errors(_stacked_phase(steer_deg, start, length, rows), fs_hz, interval_s)
        out[rows] = steering_entropies(errors, alpha)
    return out


def run_entropy_alpha(steer_rad: np.ndarray, fs_hz: float, interval_s: float = 0.15, percentile: float = 90.0) -> float:
    """alpha of the steering entropy from one whole run: the ``percentile`` of |prediction error| [deg]."""
    return entropy_alpha(steering_prediction_errors(np.degrees(np.asarray(steer_rad, dtype=float)), fs_hz, interval_s), percentile)


def sample_rate_hz(t_s: np.ndarray) -> float:
    """Sampling rate from the median time step."""
    return 1.0 / median_time_step_s(t_s)


def conflict_params(cfg) -> ConflictParams:
    """The conflict definitions' parameters from the ``metrics`` section."""
    return ConflictParams(cfg.weber_fraction, cfg.curve_threshold_fraction, cfg.conflict_max_window, cfg.conflict_torque)


def conflict_tables(torques: WindowTorques, phases: PhaseSamples, params: ConflictParams,
                    definitions: list[str] | None = None, haptic_rows: np.ndarray | None = None) -> dict[str, dict[str, np.ndarray]]:
    """definition -> {conflict_time_pct, conflict_torque_nm, conflict_torque_all_nm}, one value per
    phase row of ``phases`` (the windows' phases: :func:`~pipeline.metrics.conflict.phase_conflict`
    of each, summed over the flat layout).

    A row without a controller is NaN, without computing it. ``haptic_rows``: which rows have
    one (several runs laid end to end, some manual; the flat layout); default: all of them when
    T_hsc has a finite sample, else none (one run).
    """
    n_rows = phases.length.size
    names = definitions or list(DEFINITIONS)
    definitions_used = [get_definition(name) for name in names]
    if haptic_rows is None:
        haptic_rows = np.full(n_rows, bool(np.isfinite(torques.hsc).any()))
    out = {name: {c: np.full(n_rows, np.nan) for c in CONFLICT_COLUMNS} for name in names}
    if not haptic_rows.any():  # no controller, no conflict (a manual run)
        return out
    if not haptic_rows.all():
        if not isinstance(torques, FlatWindowTorques):
            raise ValueError("rows without a controller among others need the flat layout (flat_window_torques)")
        torques, phases = torques.of_rows(haptic_rows)
    # the 2-D layout's valid samples, row by row, are the flat layout
    flat = (lambda values: values) if isinstance(torques, FlatWindowTorques) else (lambda values: values[torques.valid])
    indicators = [definition(torques, params) for definition in definitions_used]
    # every definition's sums in one reduction each: one row per definition
    in_conflict = np.stack([flat(indicator.mask) for indicator in indicators])
    diff = np.abs(np.stack([flat(indicator.opponent) for indicator in indicators]) - flat(torques.driver))
    columns = conflict_columns(phases.length, phases.sum(in_conflict), phases.sum(np.where(in_conflict, diff, 0.0)),
                               phases.sum(diff), params.torque)
    for i, name in enumerate(names):
        for c, values in columns.items():
            out[name][c][haptic_rows] = values[i]
    return out


def conflict_indicator(df: pd.DataFrame, segments: pd.DataFrame, cfg, definition: str | None = None) -> np.ndarray:
    """Per-sample conflict indicator O(t) of a run (False outside every curve window).

    Each curve's window is evaluated as in :func:`pipeline.metrics.batch.curve_metrics` (window maxima per curve),
    then written back to the run's samples; for figures of the conflict over a whole run.
    """
    windows = curve_windows(segments, len(df))
    torques = window_torques(df, windows)
    indicator = get_definition(definition or cfg.conflict_definition)(torques, conflict_params(cfg))
    out = np.zeros(len(df), dtype=bool)
    out[windows.index[indicator.mask]] = True
    return out
