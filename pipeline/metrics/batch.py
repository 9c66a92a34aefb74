"""The curve table of one run or of many runs computed together (METHOD.md section 7).

:func:`curve_metrics` is the metrics of every curve and phase of one run;
:func:`curve_metric_columns_of_runs` computes several runs at once, laid end to end (bit for
bit what each gives alone): the metrics stage sends its runs here in chunks
(:mod:`pipeline.metrics.tables`). The formulas are :mod:`pipeline.metrics.phase_metrics`'s,
the layouts :mod:`pipeline.metrics.layout`'s; this module only prepares the runs, lays them
end to end and cuts the columns back into one table per run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.conflict import DEFINITIONS, get_definition
from pipeline.metrics.driving import lane_exceedances, sd_lateral_position, time_to_line_crossing_from_rates
from pipeline.metrics.layout import (
    FlatWindowTorques,
    PhaseSamples,
    _interleave,
    _phase_bounds,
    _phase_rows,
    _run_max_abs,
    flat_window_torques,
    phase_kinematics,
)
from pipeline.metrics.phase_metrics import (
    _NEEDED,
    _TORQUE_CHANNELS,
    CHANNELS_USED,
    CONFLICT_COLUMNS,
    METRIC_COLUMNS,
    PHASES,
    _phase_entropies,
    _phase_reversal_rates,
    conflict_params,
    conflict_tables,
    run_entropy_alpha,
)
from pipeline.schema import median_time_step_s


#: the kinematics :func:`curve_metric_columns` reads (TLC from the rates, the peak lateral acceleration)
_METRIC_KINEMATICS = ("lateral_rate_mps", "along_rate_mps", "heading_error_rate_radps", "lateral_acc_mps2")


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
