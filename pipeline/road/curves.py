"""Curves found in a curvature signal: where each starts and ends, and its sign.

The road's own centreline (:func:`pipeline.road.geometry.road_from_centreline`) and the
segmentation of a run's ``curvature`` channel (:mod:`pipeline.segment.curves`) find curves by
the same rule, so the rule lives here, below both (the segment stage reads the road, never
the other way round).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Fewest samples on a curvature edge that a straight line is fitted to.
_FIT_MIN_SAMPLES = 3


def curves_from_curvature(station: np.ndarray, curvature: np.ndarray, cfg: Any, arc_start: bool = False) -> tuple[np.ndarray, ...]:
    """Curves found in a curvature signal: start and end stations [m] and sign (+1 left).

    A curve is a run of samples with ``|curvature| > cfg.curvature_threshold`` of one sign
    spanning at least ``cfg.min_curve_length_m`` of station; a run that begins at the first
    sample (the log starts inside a curve) is dropped because its start is unknown. With
    ``arc_start`` a fourth array: the station where the entry edge reaches the arc's plateau.
    """
    thr = cfg.curvature_threshold
    label = np.sign(curvature) * (np.abs(curvature) > thr)
    label = np.nan_to_num(label)
    bounds = np.flatnonzero(np.diff(label) != 0) + 1
    starts = np.concatenate([[0], bounds])
    ends = np.concatenate([bounds, [label.size]])  # exclusive
    run_sign = label[starts]
    span_m = station[ends - 1] - station[starts]
    keep = (run_sign != 0) & (span_m >= cfg.min_curve_length_m) & (starts > 0)
    starts, ends, run_sign = starts[keep], ends[keep], run_sign[keep]

    abs_k = np.abs(curvature)
    s_start = np.empty(starts.size)
    s_end = np.empty(starts.size)
    s_arc = np.empty(starts.size)
    lower = station[0]
    for j, (a, b) in enumerate(zip(starts, ends)):  # one iteration per curve, not per sample
        seg = abs_k[a:b]
        peak = float(seg.max())
        cross_in = _threshold_station(station, abs_k, a - 1, a, thr)
        cross_out = _threshold_station(station, abs_k, b - 1, b, thr) if b < abs_k.size else station[b - 1]
        s_start[j], s_end[j] = cross_in, cross_out
        high = seg >= cfg.onset_fit_fraction * peak
        p = a + int(np.argmax(high))  # first sample at the top of the entry edge
        q = a + int(high.size - 1 - np.argmax(high[::-1]))  # last sample before the exit edge
        s_arc[j] = _edge_level(station[a:p + 1], abs_k[a:p + 1], float(np.median(seg[high])), station[p], cross_in, s_end[j])
        if cfg.onset == "extrapolate":
            s_start[j] = _edge_zero(station[a:p + 1], abs_k[a:p + 1], cross_in, lower, cross_in)
            if b < abs_k.size:
                s_end[j] = _edge_zero(station[q:b], abs_k[q:b], cross_out, cross_out, station[-1])
        lower = s_end[j]
    if arc_start:
        return s_start, s_end, run_sign.astype(int), s_arc
    return s_start, s_end, run_sign.astype(int)


def _threshold_station(station: np.ndarray, abs_k: np.ndarray, i: int, k: int, thr: float) -> float:
    """Station where |curvature| crosses ``thr`` between samples ``i`` and ``k`` (linear)."""
    k0, k1 = abs_k[i], abs_k[k]
    frac = 0.0 if k1 == k0 else float(np.clip((thr - k0) / (k1 - k0), 0.0, 1.0))
    return float(station[i] + frac * (station[k] - station[i]))


def _edge_level(s: np.ndarray, k: np.ndarray, level: float, fallback: float, lo: float, hi: float) -> float:
    """Station where a straight line fitted to |curvature| on an edge reaches ``level``."""
    if s.size < _FIT_MIN_SAMPLES or np.ptp(s) <= 0:
        return fallback
    slope, intercept = np.polyfit(s, k, 1)
    if slope == 0 or not np.isfinite(slope):
        return fallback
    return float(np.clip((level - intercept) / slope, lo, hi))


def _edge_zero(s: np.ndarray, k: np.ndarray, fallback: float, lo: float, hi: float) -> float:
    """Station where a straight line fitted to |curvature| on an edge reaches zero."""
    if s.size < _FIT_MIN_SAMPLES or np.ptp(s) <= 0:
        return fallback
    slope, intercept = np.polyfit(s, k, 1)
    if slope == 0 or not np.isfinite(slope):
        return fallback
    return float(np.clip(-intercept / slope, lo, hi))
