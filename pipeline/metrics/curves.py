"""Per-curve, per-phase metrics of one run (METHOD.md section 7).

A run's curves are cut into windows (prepositioning + curve phase, from the segmentation). The
conflict definitions see them as 2-D arrays, one row per curve window and one column per sample
(:class:`CurveWindows`: a window's threshold is its own maximum); every per-phase metric is a
``ufunc.reduceat`` over the phases' samples laid end to end (:class:`PhaseSamples`: no padding,
both phases of every curve in one pass), so a run's metrics are a handful of numpy passes.

Day-1 (manual) runs have no controller: their HSC-torque columns (``hsc_torque_nm``,
``feedback_torque_nm``, ``feedforward_torque_nm``) and all conflict columns are NaN, by design;
their driver-torque and driving metrics are computed as on day 2.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.conflict import DEFINITIONS, ConflictParams, WindowTorques, conflict_columns, get_definition
from pipeline.metrics.driving import (
    FrenetKinematics,
    entropy_alpha,
    frenet_kinematics,
    lane_exceedances,
    sd_lateral_position,
    steering_entropies,
    steering_prediction_errors,
    steering_reversal_rates,
    time_to_line_crossing_from_rates,
    windowed_reversal_rates,
)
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


@dataclass(frozen=True)
class CurveWindows:
    """Sample indices of every curve window of a run.

    ``index``: (n_curves, n_cols) sample index into the run (clipped where padded);
    ``prep`` / ``curve``: which columns belong to which phase; ``prep_start``/``prep_len``,
    ``curve_start``/``curve_len``: the phases as (start, length) per curve.
    """

    index: np.ndarray
    prep: np.ndarray
    curve: np.ndarray
    prep_start: np.ndarray
    prep_len: np.ndarray
    curve_start: np.ndarray
    curve_len: np.ndarray

    def take(self, values: np.ndarray) -> np.ndarray:
        """``values`` laid out as windows, NaN where padded."""
        out = np.asarray(values, dtype=float)[self.index]
        out[~(self.prep | self.curve)] = np.nan
        return out


def _phase_bounds(segments) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    # The segmentation's documented row ranges (pipeline.segment.phase_slices):
    # prepositioning = [i_prep_start, i_curve_start), curve = [i_curve_start, i_curve_end).
    # Read as columns, not row by row, because this runs once per run of a large dataset.
    i0, i1, i2 = (np.asarray(segments[c], dtype=np.int64) for c in ("i_prep_start", "i_curve_start", "i_curve_end"))
    prep_len, curve_len = i1 - i0, i2 - i1
    backwards = np.flatnonzero((prep_len < 0) | (curve_len < 0))
    if backwards.size:
        k = int(backwards[0])
        curve = np.asarray(segments["curve"])[k] if "curve" in segments else k + 1
        raise PipelineError(
            f"segmentation gives curve {curve} a phase that ends before it starts (samples: prepositioning from "
            f"{i0[k]}, curve phase from {i1[k]} to {i2[k]}; {backwards.size} curve(s) so)",
            column="i_prep_start, i_curve_start, i_curve_end",
            hint="segments must come from pipeline.segment.segment_run / segment_columns; re-run `hsc segment`")
    return i0, prep_len, i1, curve_len


def curve_windows(segments, n_samples: int) -> CurveWindows:
    """Window layout of the segmented curves of a run with ``n_samples`` samples (``segments``:
    :func:`pipeline.segment.segment_run`'s table or :func:`~pipeline.segment.segment_columns`)."""
    prep_start, prep_len, curve_start, curve_len = _phase_bounds(segments)
    total = prep_len + curve_len
    n_cols = int(total.max()) if len(total) else 0
    col = np.arange(n_cols)[None, :]
    index = np.clip(prep_start[:, None] + col, 0, max(n_samples - 1, 0))
    prep = col < prep_len[:, None]
    curve = (col >= prep_len[:, None]) & (col < total[:, None])
    return CurveWindows(index, prep, curve, prep_start, prep_len, curve_start, curve_len)


@dataclass(frozen=True)
class PhaseSamples:
    """The samples of every phase of a run end to end, in the curve table's row order
    (curve 1 prepositioning, curve 1 curve, curve 2 prepositioning, ...).

    A per-phase metric is then one ``ufunc.reduceat`` over a flat array: no padding, no masks
    and one pass for both phases; phases that overlap (curves closer together than their
    windows) each keep their own samples. ``start`` / ``length``: each phase row's first sample
    in the run and its number of samples; ``index``: the flat layout's sample indices into the run.
    """

    start: np.ndarray
    length: np.ndarray
    index: np.ndarray
    #: position in the flat layout where each non-empty row begins (reduceat's indices)
    first: np.ndarray
    nonempty: np.ndarray

    def take(self, values: np.ndarray) -> np.ndarray:
        """``values`` (one per run sample) in the flat layout."""
        return np.asarray(values, dtype=float)[self.index]

    def reduce(self, ufunc: np.ufunc, flat: np.ndarray, empty: float = np.nan) -> np.ndarray:
        """``ufunc`` reduced over each row's samples of ``flat`` (its last axis: several flat
        arrays stacked are reduced at once); ``empty`` for an empty row."""
        return self.per_row(ufunc.reduceat(flat, self.first, axis=-1), empty)

    def per_row(self, nonempty_values: np.ndarray, empty: float = np.nan) -> np.ndarray:
        """One value per row from one per non-empty row (a reduction over :attr:`first`, such as
        :func:`~pipeline.metrics.driving.lane_exceedances` with ``starts``); ``empty`` elsewhere."""
        values = np.asarray(nonempty_values)
        out = np.full((*values.shape[:-1], self.length.size), empty, dtype=float)
        out[..., self.nonempty] = values
        return out

    def sum(self, flat: np.ndarray) -> np.ndarray:
        return self.reduce(np.add, flat, 0.0)


def phase_samples(segments: Any, sample_offset: int | np.ndarray = 0) -> PhaseSamples:
    """The phases of a run's segments (:func:`curve_windows`'s input) as :class:`PhaseSamples`:
    the row-major order of the valid samples of :func:`curve_windows`, a window being its
    prepositioning followed by its curve phase. ``sample_offset`` is added to every sample
    index (one per curve: the segments of several runs laid end to end)."""
    prep_start, prep_len, curve_start, curve_len = _phase_bounds(segments)
    start = _interleave(prep_start + sample_offset, curve_start + sample_offset).astype(np.int64)
    return _phase_rows(start, _interleave(prep_len, curve_len).astype(np.int64))


def _phase_rows(start: np.ndarray, length: np.ndarray) -> PhaseSamples:
    offsets = np.cumsum(length) - length
    index = np.arange(int(length.sum()), dtype=np.int64) - np.repeat(offsets - start, length)
    nonempty = length > 0
    return PhaseSamples(start, length, index, offsets[nonempty], nonempty)


#: Samples either side of a phase that its kinematics read: psi_e' at a sample takes psi_e of its
#: neighbours, and psi_e there takes the rates, central differences of their own neighbours.
KINEMATICS_REACH = 2


def phase_kinematics(t_s: np.ndarray, station_m: np.ndarray, lateral_m: np.ndarray, curvature_1pm: np.ndarray,
                     phases: PhaseSamples, fields: tuple[str, ...] | None = None,
                     run_starts: np.ndarray | None = None) -> FrenetKinematics:
    """:func:`~pipeline.metrics.driving.frenet_kinematics` of the run, in the flat layout of
    ``phases``: bit for bit what computing them over the whole run and taking the phases' samples gives.

    Only the samples within :data:`KINEMATICS_REACH` of a phase are computed (the phases cover
    ~60 % of a demo run): each stretch of them is differentiated as a series of its own, with
    the one-sided formula at its ends. That formula is the whole run's where a stretch ends at
    the run's first or last sample; elsewhere it differs, but only in the reach, whose values
    no phase sample reads.

    ``fields``: the :class:`~pipeline.metrics.driving.FrenetKinematics` fields wanted (default
    all); the others are None. Each field is a gather of the phases' samples (the curve
    metrics use four of the seven). ``run_starts``: the arrays are several runs laid end to end,
    beginning at these samples (sorted, the first 0, each run at least 3 samples long); each
    run's kinematics are its own.
    """
    wanted = _kinematics_fields(fields)
    n = len(t_s)
    nonempty = phases.length > 0
    if run_starts is None and (n < 3 or not nonempty.any()):
        kin = frenet_kinematics(t_s, station_m, lateral_m, curvature_1pm)
        return FrenetKinematics(**{name: phases.take(getattr(kin, name)) if name in wanted else None
                                   for name in _KINEMATICS_FIELDS})
    runs = np.zeros(1, dtype=np.int64) if run_starts is None else np.asarray(run_starts, dtype=np.int64)
    run_ends = np.append(runs[1:], n)
    start, length = phases.start[nonempty], phases.length[nonempty]
    run = np.searchsorted(runs, start, side="right") - 1
    edges = np.zeros(n + 1, dtype=np.int64)
    np.add.at(edges, np.maximum(start - KINEMATICS_REACH, runs[run]), 1)
    np.add.at(edges, np.minimum(start + length + KINEMATICS_REACH, run_ends[run]), -1)
    needed = np.cumsum(edges[:-1]) > 0
    block = np.flatnonzero(needed)
    # a stretch begins after a sample not needed, or at a run's first sample
    begins = np.ones(block.size, dtype=bool)
    begins[1:] = np.diff(block) > 1
    at_run_start = np.zeros(n, dtype=bool)
    at_run_start[runs] = True
    begins |= at_run_start[block]
    kin = frenet_kinematics(*(np.asarray(v, dtype=float)[block] for v in (t_s, station_m, lateral_m, curvature_1pm)),
                            starts=np.flatnonzero(begins))
    position = np.cumsum(needed) - 1
    at = position[phases.index]
    return FrenetKinematics(**{name: getattr(kin, name)[at] if name in wanted else None for name in _KINEMATICS_FIELDS})


_KINEMATICS_FIELDS = tuple(f.name for f in dataclasses.fields(FrenetKinematics))
#: the kinematics :func:`curve_metric_columns` reads (TLC from the rates, the peak lateral acceleration)
_METRIC_KINEMATICS = ("lateral_rate_mps", "along_rate_mps", "heading_error_rate_radps", "lateral_acc_mps2")


def _kinematics_fields(fields: tuple[str, ...] | None) -> tuple[str, ...]:
    if fields is None:
        return _KINEMATICS_FIELDS
    unknown = [f for f in fields if f not in _KINEMATICS_FIELDS]
    if unknown:
        raise ValueError(f"unknown kinematics field(s) {unknown}; FrenetKinematics has {list(_KINEMATICS_FIELDS)}")
    return tuple(fields)


def _stacked_phase(values: np.ndarray, start: np.ndarray, length: np.ndarray, rows: np.ndarray) -> np.ndarray:
    return values[start[rows, None] + np.arange(length[rows[0]])[None, :]]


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


def _run_max_abs(df, name: str) -> float:
    """max |channel| over the whole run (NaN without the channel or a finite sample)."""
    if name not in df:
        return float("nan")
    values = np.abs(np.asarray(df[name], dtype=float))
    return float(np.nanmax(values)) if np.isfinite(values).any() else float("nan")


def window_torques(df, windows: CurveWindows, run_maxima: bool = True) -> WindowTorques:
    """The run's torques (DataFrame or mapping of arrays) laid out as windows; missing
    controller channels become NaN. ``run_maxima``: also record max |T_hsc| and max |T_fb| over
    the whole run, which only ``conflict_max_window: run`` compares with."""

    def channel(name: str) -> np.ndarray:
        return windows.take(np.asarray(df[name], dtype=float)) if name in df else np.full(windows.index.shape, np.nan)

    maxima = (_run_max_abs(df, "torque_hsc"), _run_max_abs(df, "torque_fb")) if run_maxima else (None, None)
    return WindowTorques(channel("torque_driver"), channel("torque_hsc"), channel("torque_ff"), channel("torque_fb"),
                         windows.prep, windows.curve, *maxima)


@dataclass(frozen=True)
class FlatWindowTorques(WindowTorques):
    """:class:`~pipeline.metrics.conflict.WindowTorques` of a run's windows laid end to end, in
    the flat layout of ``phases`` (a window = its prepositioning row followed by its curve row).

    The arrays are 1-D, with no padding; the two window reductions are ``ufunc.reduceat``s over
    the windows' samples, spread back over them. The conflict definitions give the same
    indicator on the window's samples as on the 2-D layout (tests/metrics/test_phase_samples.py).
    """

    phases: PhaseSamples | None = None

    def _windows(self) -> tuple[np.ndarray, np.ndarray]:
        length = self.phases.length[0::2] + self.phases.length[1::2]
        return (np.cumsum(length) - length)[length > 0], length[length > 0]

    def _window_max_abs(self, values: np.ndarray) -> np.ndarray:
        first, length = self._windows()
        return np.repeat(np.maximum.reduceat(np.abs(values), first), length)

    def prep_mean_abs(self, values: np.ndarray) -> np.ndarray:
        n_prep = self.phases.length[0::2]
        with np.errstate(invalid="ignore", divide="ignore"):
            level = self.phases.sum(np.abs(values))[0::2] / n_prep
        return np.repeat(level, n_prep + self.phases.length[1::2])

    def per_window(self, run_max: np.ndarray | float) -> np.ndarray:
        return np.asarray(run_max, dtype=float)

    def of_rows(self, rows: np.ndarray) -> tuple[FlatWindowTorques, PhaseSamples]:
        """The torques and phases of the phase rows ``rows`` (a mask keeping both rows of each
        window it keeps), in a flat layout of their own."""
        kept = np.repeat(rows, self.phases.length)
        phases = _phase_rows(self.phases.start[rows], self.phases.length[rows])

        def sub(values):
            return values[kept] if isinstance(values, np.ndarray) and values.ndim else values

        return FlatWindowTorques(sub(self.driver), sub(self.hsc), sub(self.ff), sub(self.fb), sub(self.prep), sub(self.curve),
                                 sub(self.run_max_hsc), sub(self.run_max_fb), phases=phases), phases


def flat_window_torques(df, phases: PhaseSamples, run_maxima: bool = True) -> FlatWindowTorques:
    """:func:`window_torques` in the flat layout of ``phases``."""

    def channel(name: str) -> np.ndarray:
        return phases.take(df[name]) if name in df else np.full(phases.index.size, np.nan)

    prep = np.repeat(np.arange(phases.length.size) % 2 == 0, phases.length)
    maxima = (_run_max_abs(df, "torque_hsc"), _run_max_abs(df, "torque_fb")) if run_maxima else (None, None)
    return FlatWindowTorques(channel("torque_driver"), channel("torque_hsc"), channel("torque_ff"), channel("torque_fb"),
                             prep, ~prep, *maxima, phases=phases)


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


def curve_metrics(
    df: pd.DataFrame,
    segments: pd.DataFrame,
    cfg,
    lane_width_m: float = 3.6,
    car_width_m: float = 1.8,
    definition: str | None = None,
    all_definitions: bool = False,
    entropy_alpha_deg: float | None = None,
) -> pd.DataFrame | tuple[pd.DataFrame, pd.DataFrame]:
    """Metrics of every curve and phase of one run.

    Parameters
    ----------
    df : DataFrame
        Canonical run channels (METHOD.md section 2). Needs ``t, station, lateral, curvature,
        steer, torque_driver``; ``torque_hsc, torque_ff, torque_fb`` on haptic runs.
    segments : DataFrame
        ``pipeline.segment.segment_run`` output: one row per curve with ``curve, direction,
        complete`` and the phase indices.
    cfg : metrics Config
        Weber fraction, conflict definition, SRR gap and cut-off, TLC cap.
    lane_width_m, car_width_m : float
        From the road section.
    entropy_alpha_deg : float, optional
        alpha of the steering entropy [deg] (the participant's baseline); None = from this
        run's whole signal (:func:`run_entropy_alpha`).
    definition : str, optional
        Conflict definition (default ``cfg.conflict_definition``).
    all_definitions : bool
        Also return the conflict metrics under every definition of ``DEFINITIONS`` (long
        table: curve, direction, phase, complete, conflict_definition, conflict columns).

    Returns
    -------
    DataFrame with one row per curve and phase (prepositioning first): ``curve, direction,
    phase, complete, n_samples, duration_s``, :data:`METRIC_COLUMNS` (see docs/metrics.md) and
    ``conflict_definition``.

    Notes
    -----
    * torque metrics: mean |T| over the phase's samples.
    * conflict: the named definition (pipeline.metrics.conflict), window = prepositioning +
      curve phase of the curve (max|T| over it, or over the run: ``conflict_max_window``);
      :func:`~pipeline.metrics.conflict.phase_conflict` per phase (``conflict_torque``).
    * ``srr_per_min``: steering reversal rate of the steering-wheel angle in degrees:
      reversals of the whole run counted in the phase where they complete
      (``srr_window: whole_run``) or :func:`~pipeline.metrics.driving.steering_reversal_rate`
      of the phase alone (``window``).
    * ``lane_exceedances``, ``lane_exceedance_s``: number and duration of the phase's runs of
      |lateral| > lane_width/2 - car_width/2 (:func:`~pipeline.metrics.driving.lane_exceedances`).
    * ``steering_entropy``: :func:`~pipeline.metrics.driving.steering_entropy` of the phase
      with the given alpha.
    * ``tlc_min_s``: minimum over the phase of
      :func:`~pipeline.metrics.driving.time_to_line_crossing` (kinematics from the whole run,
      :func:`phase_kinematics`).
    * ``sdlp_m``: sample SD of ``lateral`` over the phase.
    * ``lat_acc_max_mps2``: max |V psi'| over the phase
      (:func:`~pipeline.metrics.driving.frenet_kinematics`).
    """
    table, long = curve_metric_columns(df, segments, cfg, lane_width_m, car_width_m, definition, all_definitions,
                                       entropy_alpha_deg)
    if not all_definitions:
        return pd.DataFrame(table)
    return pd.DataFrame(table), pd.DataFrame(long)


def _interleave(prep: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Per-curve values of the two phases as rows (curve 1 prep, curve 1 curve, curve 2 prep, ...)."""
    return np.stack([np.asarray(prep), np.asarray(curve)], axis=1).reshape(-1)


def curve_metric_columns(df, segments, cfg, lane_width_m: float = 3.6, car_width_m: float = 1.8,
                         definition: str | None = None, all_definitions: bool = False,
                         entropy_alpha_deg: float | None = None, median_dt_s: float | None = None) -> tuple[dict, dict | None]:
    """:func:`curve_metrics` as dicts of column arrays (cheap to concatenate over many runs);
    ``df`` and ``segments`` may be DataFrames or mappings of arrays; ``median_dt_s``: the run's
    :func:`median_time_step_s` when the caller has it."""
    run = MetricRun(df, segments, entropy_alpha_deg, median_dt_s)
    return curve_metric_columns_of_runs([run], cfg, lane_width_m, car_width_m, definition, all_definitions)[0]


@dataclass(frozen=True)
class MetricRun:
    """One run's inputs to :func:`curve_metric_columns_of_runs` (the arguments of
    :func:`curve_metric_columns` that differ from run to run)."""

    channels: Any
    segments: Any
    entropy_alpha_deg: float | None = None
    median_dt_s: float | None = None


@dataclass
class _Run:
    """A run prepared for the batch: float64 channels, sampling rate, phase bounds and keys."""

    ch: dict
    n: int
    fs: float
    alpha: float
    bounds: tuple
    curve: np.ndarray
    direction: np.ndarray
    complete: np.ndarray

    @property
    def regular(self) -> bool:
        """Batched with other runs: 3 samples or more and a phase with samples (else alone,
        where the kinematics fall back to the whole run)."""
        return self.n >= 3 and bool(((self.bounds[1] > 0) | (self.bounds[3] > 0)).any())


def _prepare(run: MetricRun, cfg) -> _Run:
    df, segments = run.channels, run.segments
    missing = [c for c in _NEEDED if c not in df]
    if missing:
        raise PipelineError(f"run lacks channel(s) {missing}", hint="re-run `hsc ingest` with a column mapping for them")
    # one conversion per channel: pandas column access costs more than most metrics below
    ch = {c: np.asarray(df[c], dtype=float) for c in CHANNELS_USED if c in df}
    n = len(ch["t"])
    fs = float("nan") if n < 2 else 1.0 / (median_time_step_s(ch["t"]) if run.median_dt_s is None else run.median_dt_s)
    alpha = run.entropy_alpha_deg
    if alpha is None:
        alpha = run_entropy_alpha(ch["steer"], fs, cfg.entropy_interval_s, cfg.entropy_alpha_percentile) if n > 1 else float("nan")
    n_curves = len(segments["curve"])
    complete = np.asarray(segments["complete"], dtype=bool) if "complete" in segments else np.ones(n_curves, bool)
    return _Run(ch, n, fs, alpha, _phase_bounds(segments), np.asarray(segments["curve"]),
                np.asarray(segments["direction"], dtype=object), complete)


@dataclass(frozen=True)
class RunsEndToEnd:
    """The channels of :func:`curve_metric_columns_of_runs`'s runs, already laid end to end in
    their order (:func:`pipeline.schema.read_runs_end_to_end`; NaN where a run lacks a channel),
    with each run's number of samples: the batch then uses them instead of copying the runs' own."""

    channels: dict
    lengths: list


def curve_metric_columns_of_runs(runs: list[MetricRun], cfg, lane_width_m: float = 3.6, car_width_m: float = 1.8,
                                 definition: str | None = None, all_definitions: bool = False,
                                 end_to_end: RunsEndToEnd | None = None) -> list[tuple[dict, dict | None]]:
    """:func:`curve_metric_columns` of each of several runs, computed together: bit for bit the
    columns each run gives alone.

    The runs are laid end to end and every metric is computed once over all their phases (a
    per-phase metric is a reduction over its own samples; a run's kinematics, filter and
    thresholds stay its own). A run makes ~1,000 numpy calls alone, most on arrays of its ~24
    phase rows: computed 16 at a time, a demo run's metrics took 4.3-4.6 ms instead of 5.1 ms.
    A run with fewer than 3 samples or no phase sample is computed alone. ``end_to_end``: the
    runs' channels as the caller laid them end to end (each run's channels are views of them).
    """
    definition = definition or cfg.conflict_definition
    get_definition(definition)
    names = list(DEFINITIONS) if all_definitions else [definition]
    prepared = [_prepare(run, cfg) for run in runs]
    if len(prepared) == 1:
        batch = [0]  # alone, whatever it is
    else:
        batch = [k for k, run in enumerate(prepared) if run.regular]
    out: list[Any] = [None] * len(prepared)
    if batch:
        laid = end_to_end.channels if end_to_end is not None and len(batch) == len(prepared) > 1 else None
        if laid is not None and list(end_to_end.lengths) != [run.n for run in prepared]:
            raise ValueError("end_to_end does not hold these runs: its run lengths differ")
        for k, columns in zip(batch, _columns_of_runs([prepared[k] for k in batch], cfg, definition, names,
                                                       lane_width_m, car_width_m, laid)):
            out[k] = columns
    for k in range(len(prepared)):
        if out[k] is None:
            out[k] = _columns_of_runs([prepared[k]], cfg, definition, names, lane_width_m, car_width_m)[0]
    return [(table, long if all_definitions else None) for table, long in out]


def _columns_of_runs(runs: list[_Run], cfg, definition: str, names: list[str], lane_width_m: float,
                     car_width_m: float, laid: dict | None = None) -> list[tuple[dict, dict]]:
    """The curve table's and the long conflict table's columns of each run, computed over the
    runs laid end to end (``laid``: their channels so laid already, else they are copied so); a
    phase row's sample indices are into that layout, each run's rows contiguous in run order."""
    n_runs = len(runs)
    lengths = np.array([run.n for run in runs], dtype=np.int64)
    run_starts = np.cumsum(lengths) - lengths
    n_curves = np.array([len(run.curve) for run in runs], dtype=np.int64)

    def channel(name: str) -> np.ndarray:
        if laid is not None and name in laid:
            return np.asarray(laid[name], dtype=float)
        if n_runs == 1:
            return runs[0].ch[name] if name in runs[0].ch else np.full(runs[0].n, np.nan)
        return np.concatenate([run.ch[name] if name in run.ch else np.full(run.n, np.nan) for run in runs])

    ch = {name: channel(name) for name in CHANNELS_USED}
    bounds = [np.concatenate([run.bounds[i] for run in runs]) if n_runs > 1 else runs[0].bounds[i] for i in range(4)]
    sample_offset = np.repeat(run_starts, n_curves)
    phases = _phase_rows(_interleave(bounds[0] + sample_offset, bounds[2] + sample_offset).astype(np.int64),
                         _interleave(bounds[1], bounds[3]).astype(np.int64))
    n_phase = phases.length
    run_of_row = np.repeat(np.arange(n_runs), 2 * n_curves)
    fs = np.array([run.fs for run in runs])
    fs_row = fs[run_of_row]
    run_maxima = cfg.conflict_max_window == "run"

    torques = _batch_torques(ch, phases, runs, run_of_row, run_maxima)
    # a run has a controller when T_hsc has a finite sample in its phases
    haptic = np.bincount(run_of_row, weights=phases.sum(np.isfinite(torques.hsc)), minlength=n_runs) > 0
    haptic_row = haptic[run_of_row]
    conflicts = conflict_tables(torques, phases, conflict_params(cfg), names, haptic_rows=haptic_row)

    kin = phase_kinematics(ch["t"], ch["station"], ch["lateral"], ch["curvature"], phases, fields=_METRIC_KINEMATICS,
                           run_starts=run_starts if n_runs > 1 else None)
    lateral = phases.take(ch["lateral"])
    tlc = time_to_line_crossing_from_rates(lateral, kin.lateral_rate_mps, kin.along_rate_mps, kin.heading_error_rate_radps,
                                           lane_width_m, car_width_m, cfg.tlc_cap_s)
    steer_deg = np.degrees(ch["steer"])
    row_starts = np.cumsum(2 * n_curves) - 2 * n_curves

    with np.errstate(invalid="ignore", divide="ignore"):
        cols = {"n_samples": n_phase, "duration_s": n_phase / (fs_row if n_runs > 1 else fs[0])}
        # the torques in the flat layout are the conflict definitions' (gathered once)
        flat_torques = {"torque_driver": torques.driver, "torque_hsc": torques.hsc, "torque_ff": torques.ff, "torque_fb": torques.fb}
        for column, name in _TORQUE_CHANNELS.items():
            mean = phases.sum(np.abs(flat_torques[name])) / n_phase
            cols[column] = mean if column == "driver_torque_nm" else np.where(haptic_row, mean, np.nan)
        cols.update(conflicts[definition])
        cols["srr_per_min"] = _batch_reversal_rates(steer_deg, phases, runs, run_starts, row_starts, n_curves, fs_row, cfg)
        cols["tlc_min_s"] = phases.reduce(np.minimum, tlc)
        cols["sdlp_m"] = np.where(n_phase > 1, phases.per_row(sd_lateral_position(lateral, starts=phases.first)), np.nan)
        cols["lat_acc_max_mps2"] = phases.reduce(np.maximum, np.abs(kin.lateral_acc_mps2))
        count, duration = lane_exceedances(lateral, fs_row[phases.nonempty] if n_runs > 1 else fs[0], lane_width_m,
                                           car_width_m, starts=phases.first)
        cols["lane_exceedances"] = phases.per_row(count)
        cols["lane_exceedance_s"] = phases.per_row(duration)
        cols["steering_entropy"] = _batch_entropies(steer_deg, phases, runs, row_starts, n_curves, cfg.entropy_interval_s)

    out = []
    for k, run in enumerate(runs):
        rows = slice(int(row_starts[k]), int(row_starts[k] + 2 * n_curves[k]))
        keys = {
            "curve": np.repeat(run.curve, 2),
            "direction": np.repeat(run.direction, 2),
            "phase": np.tile(np.array(PHASES, dtype=object), int(n_curves[k])),
            "complete": np.repeat(run.complete, 2),
        }
        table = dict(keys)
        for c in ["n_samples", "duration_s", *METRIC_COLUMNS]:
            table[c] = cols[c][rows]
        table["conflict_definition"] = np.full(2 * int(n_curves[k]), definition, dtype=object)
        long = {key: np.tile(v, len(names)) for key, v in keys.items()}
        long["conflict_definition"] = np.repeat(np.array(names, dtype=object), 2 * int(n_curves[k]))
        for c in CONFLICT_COLUMNS:
            long[c] = np.concatenate([conflicts[name][c][rows] for name in names])
        out.append((table, long))
    return out


def _batch_torques(ch: dict, phases: PhaseSamples, runs: list[_Run], run_of_row: np.ndarray,
                   run_maxima: bool) -> FlatWindowTorques:
    """The runs' torques in the flat layout (:func:`flat_window_torques`); with ``run_maxima``,
    max |T_hsc| and max |T_fb| of each sample's own run."""
    if len(runs) == 1:
        return flat_window_torques(ch, phases, run_maxima)
    torques = flat_window_torques(ch, phases, run_maxima=False)
    if not run_maxima:
        return torques
    samples_of_run = np.bincount(run_of_row, weights=phases.length, minlength=len(runs)).astype(np.int64)
    hsc, fb = (np.repeat([_run_max_abs(run.ch, name) for run in runs], samples_of_run) for name in ("torque_hsc", "torque_fb"))
    return dataclasses.replace(torques, run_max_hsc=hsc, run_max_fb=fb)


def _batch_reversal_rates(steer_deg: np.ndarray, phases: PhaseSamples, runs: list[_Run], run_starts: np.ndarray,
                          row_starts: np.ndarray, n_curves: np.ndarray, fs_row: np.ndarray, cfg) -> np.ndarray:
    """:func:`_phase_reversal_rates` of every run's phase rows (the whole-run filter of each run;
    ``window``: phases of equal length and sampling rate filtered together)."""
    if cfg.srr_window == "window" and len(runs) > 1:
        out = np.full(phases.length.size, np.nan)
        for fs in np.unique(fs_row):
            rows = np.flatnonzero(fs_row == fs)
            out[rows] = _phase_reversal_rates(steer_deg, phases.start[rows], phases.length[rows], fs, cfg.srr_gap_deg,
                                              cfg.srr_cutoff_hz, "window")
        return out
    parts = []
    for k, run in enumerate(runs):
        rows = slice(int(row_starts[k]), int(row_starts[k] + 2 * n_curves[k]))
        first = int(run_starts[k])
        parts.append(_phase_reversal_rates(steer_deg[first:first + run.n], phases.start[rows] - first, phases.length[rows],
                                           run.fs, cfg.srr_gap_deg, cfg.srr_cutoff_hz, cfg.srr_window))
    return np.concatenate(parts) if len(parts) > 1 else parts[0]


def _batch_entropies(steer_deg: np.ndarray, phases: PhaseSamples, runs: list[_Run], row_starts: np.ndarray,
                     n_curves: np.ndarray, interval_s: float) -> np.ndarray:
    """:func:`_phase_entropies` of every run's phase rows, runs of one sampling rate and alpha together."""
    if len(runs) == 1:
        return _phase_entropies(steer_deg, phases.start, phases.length, runs[0].fs, runs[0].alpha, interval_s)
    out = np.full(phases.length.size, np.nan)
    by_rate_and_alpha: dict[tuple[float, float], list[int]] = {}
    for k, run in enumerate(runs):
        by_rate_and_alpha.setdefault((run.fs, run.alpha), []).append(k)
    for (fs, alpha), members in by_rate_and_alpha.items():
        rows = np.concatenate([np.arange(row_starts[k], row_starts[k] + 2 * n_curves[k]) for k in members])
        out[rows] = _phase_entropies(steer_deg, phases.start[rows], phases.length[rows], fs, alpha, interval_s)
    return out


def conflict_indicator(df: pd.DataFrame, segments: pd.DataFrame, cfg, definition: str | None = None) -> np.ndarray:
    """Per-sample conflict indicator O(t) of a run (False outside every curve window).

    Each curve's window is evaluated as in :func:`curve_metrics` (window maxima per curve),
    then written back to the run's samples; for figures of the conflict over a whole run.
    """
    windows = curve_windows(segments, len(df))
    torques = window_torques(df, windows)
    indicator = get_definition(definition or cfg.conflict_definition)(torques, conflict_params(cfg))
    out = np.zeros(len(df), dtype=bool)
    out[windows.index[indicator.mask]] = True
    return out
