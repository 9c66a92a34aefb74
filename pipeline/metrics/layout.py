"""How the samples of a run's curve windows and phases are laid out for the metrics (METHOD.md section 7).

The machinery under the per-phase formulas (:mod:`pipeline.metrics.phase_metrics`) and the
batches of runs (:mod:`pipeline.metrics.batch`); it computes no metric itself.

* :class:`CurveWindows`: a 2-D layout, one row per curve window (prepositioning + curve phase)
  and one column per sample, padded; the conflict definitions take a window's threshold from
  its own maximum.
* :class:`PhaseSamples`: the phases' samples laid end to end in the curve table's row order
  (no padding), so a per-phase metric is one ``ufunc.reduceat``; several runs laid end to end
  are one such layout (``sample_offset``).
* :func:`window_torques` / :class:`FlatWindowTorques`: the run's torques in either layout.
* :func:`phase_kinematics`: the Frenet kinematics of only the samples the phases read.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.errors import PipelineError
from pipeline.metrics.conflict import WindowTorques
from pipeline.metrics.driving import FrenetKinematics, frenet_kinematics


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


def _interleave(prep: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Per-curve values of the two phases as rows (curve 1 prep, curve 1 curve, curve 2 prep, ...)."""
    return np.stack([np.asarray(prep), np.asarray(curve)], axis=1).reshape(-1)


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


def _kinematics_fields(fields: tuple[str, ...] | None) -> tuple[str, ...]:
    if fields is None:
        return _KINEMATICS_FIELDS
    unknown = [f for f in fields if f not in _KINEMATICS_FIELDS]
    if unknown:
        raise ValueError(f"unknown kinematics field(s) {unknown}; FrenetKinematics has {list(_KINEMATICS_FIELDS)}")
    return tuple(fields)


def _stacked_phase(values: np.ndarray, start: np.ndarray, length: np.ndarray, rows: np.ndarray) -> np.ndarray:
    return values[start[rows, None] + np.arange(length[rows[0]])[None, :]]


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
