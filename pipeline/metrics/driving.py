"""Driving metrics: steering reversal rate, time-to-line-crossing, SDLP, lateral acceleration.

All functions take plain arrays (one phase of one curve, or a whole run for the kinematics)
and return numbers or arrays; none reads files. Units are in the names.

Road-relative kinematics (:func:`frenet_kinematics`) are derived from the channels every
canonical run has (``t``, ``station``, ``lateral``, ``curvature``), so that the driving metrics
do not depend on an optional ``psi`` channel or on the road file.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = [
    "steering_reversal_rate",
    "steering_reversal_rates",
    "reversal_count",
    "reversal_samples",
    "windowed_reversal_rates",
    "lane_exceedances",
    "steering_prediction_errors",
    "entropy_alpha",
    "steering_entropy",
    "steering_entropies",
    "FrenetKinematics",
    "frenet_kinematics",
    "time_to_line_crossing",
    "time_to_line_crossing_from_rates",
    "sd_lateral_position",
]


# --------------------------------------------------------------------------------------------
# Steering-wheel reversal rate
# --------------------------------------------------------------------------------------------
@lru_cache(maxsize=32)
def _butterworth(fs_hz: float, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray]:
    # imported here: scipy.signal costs ~1 s at start-up, and the stages that only aggregate
    # metrics (classify, objective) import this module without filtering anything
    from scipy.signal import butter

    return butter(2, cutoff_hz / (fs_hz / 2.0))


def _lowpass_zero_phase(angle_deg: np.ndarray, fs_hz: float, cutoff_hz: float | None) -> np.ndarray:
    if cutoff_hz is None:
        return angle_deg
    b, a = _butterworth(float(fs_hz), float(cutoff_hz))
    # MATLAB's filtfilt pads 3 * (filter order) samples by odd reflection; scipy's default pads
    # 3 * (order + 1). Matching the reference implementation exactly needs MATLAB's length.
    padlen = 3 * (max(len(a), len(b)) - 1)
    from scipy.signal import filtfilt

    return filtfilt(b, a, angle_deg, axis=-1, padlen=min(padlen, angle_deg.shape[-1] - 1))


def _stationary_points(filtered: np.ndarray) -> np.ndarray:
    """Indices of the stationary points of a 1-D signal, as the reference MATLAB code finds them.

    With d = [0, diff(x)], sample k is stationary when the sign of d changes by 2 between k
    and k + 1 (a strict local extremum), or when d[k] == 0 (the first sample and plateaus).
    """
    d = np.concatenate([[0.0], np.diff(filtered)])
    sign = np.sign(d)
    return np.flatnonzero((np.abs(sign[:-1] - sign[1:]) == 2) | (d[:-1] == 0))


def _upward_reversal_positions(values: list[float], gap: float) -> list[int]:
    """Positions (into ``values``) of the stationary points that complete an upward reversal."""
    # Sequential by nature (each reversal resets the reference point); runs over the few
    # stationary points of the low-passed signal, never over samples.
    out = []
    ref = values[0] if values else 0.0
    for k, v in enumerate(values):
        if v - ref > gap:
            out.append(k)
            ref = v
        elif v <= ref:
            ref = v
    return out


def _upward_reversals(values: list[float], gap: float) -> int:
    return len(_upward_reversal_positions(values, gap))


def _reversals(filtered: np.ndarray, gap: float) -> int:
    """Upward plus downward reversals of one low-passed 1-D signal (steps 2 and 3 below)."""
    values = filtered[_stationary_points(filtered)]
    return _upward_reversals(values.tolist(), gap) + _upward_reversals((-values).tolist(), gap)


def reversal_count(angle_deg: np.ndarray, fs_hz: float, gap_deg: float = 2.0, cutoff_hz: float | None = 0.6) -> int:
    """Number of steering reversals of at least ``gap_deg`` (upwards plus downwards).

    See :func:`steering_reversal_rate` for the algorithm.
    """
    x = np.asarray(angle_deg, dtype=float)
    if x.size < 2:
        return 0
    return _reversals(_lowpass_zero_phase(x, fs_hz, cutoff_hz), gap_deg)


def steering_reversal_rate(angle_deg: np.ndarray, fs_hz: float, gap_deg: float = 2.0, cutoff_hz: float | None = 0.6) -> float:
    """Steering-wheel reversal rate [reversals per minute] (SAE J2944; Markkula & Engstrom 2006).

    Parameters
    ----------
    angle_deg : 1-D array
        Steering-wheel angle [deg], sampled at a constant rate.
    fs_hz : float
        Sampling rate [Hz].
    gap_deg : float
        Gap size: the smallest change of the filtered angle between two stationary points
        that counts as a reversal [deg]. 2 deg by default (METHOD.md section 7); Markkula &
        Engstrom recommend 3 deg (visual load) and 0.1 deg (cognitive load).
    cutoff_hz : float or None
        Cut-off of the low-pass filter [Hz]; ``None`` skips filtering.

    Returns
    -------
    float
        Reversals per minute: N / T * 60 with T = (n - 1) / fs the sequence duration.

    Notes
    -----
    1. Low-pass: 2nd-order Butterworth, applied forwards and backwards (zero phase, MATLAB
       ``filtfilt`` padding of 3 * order samples by odd reflection).
    2. Stationary points of the filtered angle theta_f: with d = [0, diff(theta_f)], sample k
       where sign(d) changes by 2 from k to k + 1, or where d[k] = 0.
    3. Upward reversals: walk the stationary points keeping a reference point; a point more
       than ``gap_deg`` above the reference is a reversal and becomes the new reference; a
       point at or below the reference becomes the reference. Downward reversals: the same on
       -theta_f. N = upward + downward.

    This reproduces the reference MATLAB implementation ``metric_ReversalRate_VTEC`` of
    Markkula & Engstrom (2006) exactly: on its test sequences it gives 12.0 (baseline) and
    19.2 (visual task) reversals/min at 3 deg / 0.6 Hz, and 64.8 (baseline) and 132.0
    (cognitive task) at 0.1 deg / 2 Hz (tests/metrics/test_metrics_driving.py).

    References
    ----------
    Markkula, G. and Engstrom, J. (2006). A steering wheel reversal rate metric for assessing
    effects of visual and cognitive secondary task load. 13th ITS World Congress, London.
    SAE J2944 (2015), Operational definitions of driving performance measures and statistics.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 60, 0.01)
    >>> angle = 10 * np.sin(2 * np.pi * 0.1 * t)  # 6 cycles per minute -> 12 reversals
    >>> round(steering_reversal_rate(angle, 100.0, gap_deg=2.0, cutoff_hz=0.6))
    12
    """
    x = np.asarray(angle_deg, dtype=float)
    if x.size < 2:
        return float("nan")
    duration_s = (x.size - 1) / fs_hz
    return reversal_count(x, fs_hz, gap_deg, cutoff_hz) / duration_s * 60.0


def steering_reversal_rates(angle_deg: np.ndarray, fs_hz: float, gap_deg: float = 2.0, cutoff_hz: float | None = 0.6) -> np.ndarray:
    """:func:`steering_reversal_rate` of each row of a 2-D array of equal-length sequences.

    The rows are low-pass filtered in one call; only the walk over each row's stationary
    points is per row.
    """
    x = np.atleast_2d(np.asarray(angle_deg, dtype=float))
    if x.shape[1] < 2:
        return np.full(x.shape[0], np.nan)
    filtered = _lowpass_zero_phase(x, fs_hz, cutoff_hz)
    duration_min = (x.shape[1] - 1) / fs_hz / 60.0
    counts = [_reversals(row, gap_deg) for row in filtered]
    return np.asarray(counts, dtype=float) / duration_min


def reversal_samples(angle_deg: np.ndarray, fs_hz: float, gap_deg: float = 2.0, cutoff_hz: float | None = 0.6) -> np.ndarray:
    """Sample indices at which the steering reversals of a whole signal complete, sorted.

    The algorithm of :func:`steering_reversal_rate` (filter, stationary points, upward and
    downward walk) on the whole signal; a reversal is placed at the stationary point that
    completes it (the one more than ``gap_deg`` beyond the reference point).

    Examples
    --------
    >>> import numpy as np
    >>> angle = np.array([0.0, 1.0, 3.0, 4.0, 3.0, 1.0, 0.0, 1.0])
    >>> reversal_samples(angle, 100.0, gap_deg=2.0, cutoff_hz=None).tolist()  # up at the peak, down at the trough
    [3, 6]
    """
    x = np.asarray(angle_deg, dtype=float)
    if x.size < 2:
        return np.zeros(0, dtype=np.int64)
    filtered = _lowpass_zero_phase(x, fs_hz, cutoff_hz)
    points = _stationary_points(filtered)
    values = filtered[points]
    up = _upward_reversal_positions(values.tolist(), gap_deg)
    down = _upward_reversal_positions((-values).tolist(), gap_deg)
    return np.sort(points[np.asarray(up + down, dtype=np.int64)])


def windowed_reversal_rates(angle_deg: np.ndarray, fs_hz: float, start: np.ndarray, length: np.ndarray,
                            gap_deg: float = 2.0, cutoff_hz: float | None = 0.6) -> np.ndarray:
    """Reversal rate [1/min] of windows of one long signal, reversals found on the whole signal.

    ``metrics.srr_window: whole_run``: the signal (a whole run) is filtered and walked once
    (:func:`reversal_samples`); window i = samples ``[start[i], start[i] + length[i])`` counts
    the reversals that complete inside it, N_i, and its rate is N_i / ((length[i] - 1) / fs) * 60,
    the duration convention of :func:`steering_reversal_rate`. Unlike running that function on
    the window alone, the window's first sample is no stationary point and the filter has no
    edge inside the run, so a steering ramp through the window start is no reversal. Windows
    shorter than 2 samples get NaN.

    Examples
    --------
    Up from 0 to 30 deg (samples 0..1000), back to 20 deg (..1200), then held; the window
    [950, 1300) starts 1.5 deg below the peak:

    >>> import numpy as np
    >>> x = np.concatenate([np.linspace(0, 30, 1001), np.linspace(30, 20, 201)[1:], np.full(300, 20.0)])
    >>> reversal_samples(x, 100.0, cutoff_hz=None).tolist()  # up at the peak, down where the hold begins
    [1000, 1201]
    >>> round(float(windowed_reversal_rates(x, 100.0, [950], [350], cutoff_hz=None)[0]), 2)  # both: 2 / 3.49 s
    34.38
    >>> round(steering_reversal_rate(x[950:1300], 100.0, cutoff_hz=None), 2)  # the window alone misses the peak: 1
    17.19
    """
    start = np.asarray(start, dtype=np.int64)
    length = np.asarray(length, dtype=np.int64)
    points = reversal_samples(angle_deg, fs_hz, gap_deg, cutoff_hz)
    counts = np.searchsorted(points, start + length, side="left") - np.searchsorted(points, start, side="left")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(length >= 2, counts / ((length - 1) / fs_hz) * 60.0, np.nan)


# --------------------------------------------------------------------------------------------
# Lane exceedances
# --------------------------------------------------------------------------------------------
def lane_exceedances(lateral_m: np.ndarray, fs_hz: float, lane_width_m: float = 3.6, car_width_m: float = 1.8,
                     axis: int = -1, starts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Number and total duration [s] of lane exceedances (a car edge beyond a lane edge).

    A sample exceeds when |lateral| > lane_width/2 - car_width/2 (0.9 m by default); an
    exceedance is a run of consecutive exceeding samples, counted where it begins (an
    exceedance already under way at the first sample counts once). Duration = number of
    exceeding samples / fs. NaN samples (padding) never exceed.

    Returns ``(count, duration_s)`` reduced over ``axis``; with ``starts``, ``lateral_m`` is
    1-D and holds segments laid end to end (segment k from ``starts[k]`` to the next start,
    each non-empty: the curve metrics' phases), and there is one value per segment.

    Examples
    --------
    >>> import numpy as np
    >>> lat = np.array([0.95, 0.0, 0.0, -1.0, -1.2, 0.5, 0.92, 0.0])
    >>> n, d = lane_exceedances(lat, 10.0)
    >>> int(n), float(d)  # three runs: [0], [3, 4], [6]; 4 samples at 10 Hz
    (3, 0.4)
    >>> lane_exceedances(lat, 10.0, starts=[0, 4])[0].tolist()  # [0, 3] begins at sample 3
    [2, 2]
    """
    lat = np.asarray(lateral_m, dtype=float)
    if starts is None:  # each row a segment of the same length
        lat = np.moveaxis(lat, axis, -1)
        shape, n = lat.shape[:-1], lat.shape[-1]
        if n == 0:
            return np.zeros(shape, dtype=np.int64), np.zeros(shape)
        count, duration = lane_exceedances(lat.reshape(-1), fs_hz, lane_width_m, car_width_m,
                                           starts=np.arange(0, lat.size, n))
        return count.reshape(shape), duration.reshape(shape)
    starts = np.asarray(starts, dtype=np.int64)
    with np.errstate(invalid="ignore"):
        over = np.abs(lat) > (lane_width_m - car_width_m) / 2.0
    before = np.zeros_like(over)
    before[1:] = over[:-1]
    before[starts] = False  # a segment's first sample begins an exceedance of its own
    return np.add.reduceat(over & ~before, starts), np.add.reduceat(over, starts) / fs_hz


# --------------------------------------------------------------------------------------------
# Steering entropy
# --------------------------------------------------------------------------------------------
#: Bin edges of the steering entropy in units of alpha, on |prediction error| (Nakayama et al. 1999).
ENTROPY_EDGES = (0.5, 1.0, 2.5, 5.0)


def steering_prediction_errors(angle_deg: np.ndarray, fs_hz: float, interval_s: float = 0.15) -> np.ndarray:
    """Prediction errors of the steering angle by 2nd-order Taylor extrapolation, per row.

    The angle is resampled every k = round(interval_s * fs) samples (every k-th sample from the
    first, no filter), theta_n, and each sample is predicted from the three before it:

        theta^_n = theta_{n-1} + (theta_{n-1} - theta_{n-2})
                   + 1/2 [(theta_{n-1} - theta_{n-2}) - (theta_{n-2} - theta_{n-3})],
        e_n = theta_n - theta^_n                      (n = 3, 4, ...; Nakayama et al. 1999)

    Examples
    --------
    >>> import numpy as np
    >>> steering_prediction_errors(np.array([0.0, 1.0, 2.0, 3.0, 4.0, 6.0]), 1.0, 1.0).tolist()  # exact on a line
    [0.0, 0.0, 1.0]
    """
    x = np.asarray(angle_deg, dtype=float)
    k = max(int(round(interval_s * fs_hz)), 1)
    x = x[..., ::k]
    if x.shape[-1] < 4:
        return np.zeros(x.shape[:-1] + (0,))
    predicted = 2.5 * x[..., 2:-1] - 2.0 * x[..., 1:-2] + 0.5 * x[..., :-3]
    return x[..., 3:] - predicted


def entropy_alpha(errors: np.ndarray, percentile: float = 90.0) -> float:
    """alpha: the ``percentile`` (90th) of |prediction error| of a baseline (NaN when empty).

    Linear interpolation between order statistics (numpy's default, R type 7).
    """
    e = np.abs(np.asarray(errors, dtype=float).ravel())
    e = e[np.isfinite(e)]
    return float(np.percentile(e, percentile)) if e.size else float("nan")


def steering_entropies(errors: np.ndarray, alpha: float) -> np.ndarray:
    """Steering entropy of each row of prediction errors, given the baseline's alpha.

    Nine bins of the error, symmetric about 0, with edges at +-0.5, 1, 2.5 and 5 alpha
    (|e| <= 0.5 alpha is the middle bin; (0.5, 1], (1, 2.5], (2.5, 5] and > 5 alpha on each
    side); p_i = share of the row's errors in bin i, and

        H = - sum_i p_i log_9 p_i        (0 log 0 = 0; 0 <= H <= 1).

    Rows without errors, or a non-positive or NaN alpha, give NaN.
    """
    e = np.atleast_2d(np.asarray(errors, dtype=float))
    out = np.full(e.shape[0], np.nan)
    if e.shape[1] == 0 or not np.isfinite(alpha) or alpha <= 0:
        return out
    finite = np.isfinite(e)
    e_finite = np.where(finite, e, 0.0)
    ring = np.searchsorted(alpha * np.asarray(ENTROPY_EDGES), np.abs(e_finite), side="left")  # 0 (middle) .. 4
    bins = 4 + np.sign(e_finite).astype(np.int64) * ring  # 0 .. 8
    # one count per row and bin (bin b of row r is cell 9 r + b); a NaN error is in no bin
    n_rows = e.shape[0]
    cells = np.where(finite, bins + 9 * np.arange(n_rows)[:, None], 9 * n_rows)
    counts = np.bincount(cells.ravel(), minlength=9 * n_rows + 1)[:-1].reshape(n_rows, 9)
    p = counts / e.shape[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(p > 0, -p * np.log(p) / np.log(9.0), 0.0)
    return terms.sum(axis=1)


def steering_entropy(angle_deg: np.ndarray, fs_hz: float, alpha: float, interval_s: float = 0.15) -> float:
    """Steering entropy (Boer 1999 / Nakayama et al. 1999; SAE J2944 lists it) of one signal.

    Parameters
    ----------
    angle_deg : steering-wheel angle [deg] of the analysed window, constant sampling rate.
    fs_hz : sampling rate [Hz].
    alpha : the baseline's 90th percentile of |prediction error| [deg]
        (:func:`entropy_alpha` of :func:`steering_prediction_errors` of baseline driving).
    interval_s : resampling interval of the prediction (0.15 s, Nakayama et al.).

    Returns
    -------
    H in [0, 1]: :func:`steering_entropies` of :func:`steering_prediction_errors`. Higher =
    less predictable, more corrective steering; a smooth polynomial-like steering gives 0.

    References
    ----------
    Nakayama, O., Futami, T., Nakamura, T. and Boer, E.R. (1999). Development of a steering
    entropy method for evaluating driver workload. SAE Technical Paper 1999-01-0892.
    Boer, E.R. (2000). Behavioral entropy as an index of workload. Proc. HFES 44th Annual Meeting.
    SAE J2944 (2015).

    Examples
    --------
    >>> import numpy as np
    >>> angle = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # errors 0, 1, -2.5, 2, -0.5 at 1 Hz
    >>> round(steering_entropy(angle, 1.0, alpha=1.0, interval_s=1.0), 4)  # bins 4, 5, 2, 6, 4: shares .4 .2 .2 .2
    0.6063
    """
    x = np.asarray(angle_deg, dtype=float)
    return float(steering_entropies(steering_prediction_errors(x, fs_hz, interval_s)[None, :], alpha)[0])


# --------------------------------------------------------------------------------------------
# Road-relative kinematics
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FrenetKinematics:
    """Per-sample motion of the car relative to the road centreline.

    ``heading_error_rad``: psi_e, car heading minus road heading (positive = pointing left of
    the road direction); ``heading_error_rate_radps``: d psi_e / dt; ``speed_mps``: the car's
    speed V; ``yaw_rate_radps``: d psi / dt of the car; ``lateral_acc_mps2``: V * d psi / dt;
    ``lateral_rate_mps``: y' (= V sin psi_e); ``along_rate_mps``: s' (1 - kappa y) (= V cos psi_e).
    """

    heading_error_rad: np.ndarray
    heading_error_rate_radps: np.ndarray
    speed_mps: np.ndarray
    yaw_rate_radps: np.ndarray
    lateral_acc_mps2: np.ndarray
    lateral_rate_mps: np.ndarray
    along_rate_mps: np.ndarray


def time_derivative(t_s: np.ndarray, starts: np.ndarray | None = None):
    """``f -> numpy.gradient(f, t_s, edge_order=2)`` (``edge_order=1`` for 2 samples), bit for bit,
    with the non-uniform-spacing coefficients computed once for every signal of the run.

    numpy recomputes the coefficients from ``t`` on every call; the Frenet kinematics take three
    derivatives of each run, so sharing them makes the three ~3x faster (the same formulas, in
    numpy's order of operations: the test compares against ``numpy.gradient`` exactly).

    ``starts``: ``t_s`` holds several series laid end to end, beginning at these positions
    (sorted, the first 0, each series at least 3 samples long); each is differentiated on its
    own, as ``numpy.gradient`` of that series alone would, with the one-sided formula at both
    of its ends.
    """
    t = np.asarray(t_s, dtype=float)
    if starts is None and t.size <= 2:
        order = 2 if t.size > 2 else 1
        return lambda f: np.gradient(np.asarray(f, dtype=float), t, edge_order=order)
    dx = np.diff(t)
    # between two series the central coefficients mix them (and may divide by zero); those
    # samples are each series' first and last, which the one-sided formulas below overwrite
    with np.errstate(divide="ignore", invalid="ignore"):
        dx1, dx2 = dx[:-1], dx[1:]
        a = -(dx2) / (dx1 * (dx1 + dx2))
        b = (dx2 - dx1) / (dx1 * dx2)
        c = dx1 / (dx2 * (dx1 + dx2))
    first_at = np.zeros(1, dtype=np.int64) if starts is None else np.asarray(starts, dtype=np.int64)
    last_at = np.append(first_at[1:] - 1, t.size - 1)
    h1, h2 = dx[first_at], dx[first_at + 1]
    first = (-(2.0 * h1 + h2) / (h1 * (h1 + h2)), (h1 + h2) / (h1 * h2), -h1 / (h2 * (h1 + h2)))
    h1, h2 = dx[last_at - 2], dx[last_at - 1]
    last = (h2 / (h1 * (h1 + h2)), -(h2 + h1) / (h1 * h2), (2.0 * h2 + h1) / (h2 * (h1 + h2)))

    def derivative(f: np.ndarray) -> np.ndarray:
        f = np.asarray(f, dtype=float)
        out = np.empty_like(f)
        out[1:-1] = a * f[:-2] + b * f[1:-1] + c * f[2:]
        out[first_at] = first[0] * f[first_at] + first[1] * f[first_at + 1] + first[2] * f[first_at + 2]
        out[last_at] = last[0] * f[last_at - 2] + last[1] * f[last_at - 1] + last[2] * f[last_at]
        return out

    return derivative


def frenet_kinematics(t_s: np.ndarray, station_m: np.ndarray, lateral_m: np.ndarray, curvature_1pm: np.ndarray,
                      starts: np.ndarray | None = None) -> FrenetKinematics:
    """Heading error, yaw rate, speed and lateral acceleration from station, lateral and curvature.

    In road (Frenet) coordinates with centreline curvature kappa, a car at lateral offset y
    moving with station rate s' and lateral rate y' has

        V = sqrt(y'^2 + (s' (1 - kappa y))^2),  psi_e = atan2(y', s' (1 - kappa y)),
        psi' = kappa s' + psi_e',               a_lat = V psi'  (= V^2 kappa_path).

    Derivatives are second-order finite differences in time (``numpy.gradient``,
    ``edge_order=2``), so a constant-offset ride on an arc of radius R gives exactly
    a_lat = V^2 / (R - y) and a straight line gives exactly psi_e = its angle. ``starts``: the
    arrays hold several series laid end to end (:func:`time_derivative`), each its own.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 2, 0.01); s = 20 * t
    >>> k = frenet_kinematics(t, s, np.full_like(t, 0.5), np.full_like(t, 0.01))
    >>> round(float(k.lateral_acc_mps2[100]), 4)  # V = 20 * (1 - 0.005); a = V * 0.01 * 20
    3.98
    """
    t = np.asarray(t_s, dtype=float)
    s = np.asarray(station_m, dtype=float)
    y = np.asarray(lateral_m, dtype=float)
    kappa = np.asarray(curvature_1pm, dtype=float)
    derivative = time_derivative(t, starts)
    s_dot = derivative(s)
    y_dot = derivative(y)
    along = s_dot * (1.0 - kappa * y)
    # not np.hypot: its overflow guard costs 4x, and a car's rates are far from overflowing
    speed = np.sqrt(along * along + y_dot * y_dot)
    psi_e = np.arctan2(y_dot, along)
    psi_e_dot = derivative(psi_e)
    yaw_rate = kappa * s_dot + psi_e_dot
    return FrenetKinematics(psi_e, psi_e_dot, speed, yaw_rate, speed * yaw_rate, y_dot, along)


# --------------------------------------------------------------------------------------------
# Time to line crossing
# --------------------------------------------------------------------------------------------
def _first_positive_root(a: np.ndarray, b: np.ndarray, c: np.ndarray, b_squared: np.ndarray | None = None,
                         four_a: np.ndarray | None = None) -> np.ndarray:
    """Smallest tau > 0 with a tau^2 + b tau + c = 0 (inf where there is none), elementwise.

    Numerically stable pair of roots q / a and c / q with q = -(b + sign(b) sqrt(b^2 - 4ac)) / 2;
    for a = 0 the second is the linear root -c / b and the first is +-inf, so no special case.
    ``b_squared`` and ``four_a``: b * b and 4 * a when the caller solves several c for one a, b
    (TLC's two lane edges); the result is the same, bit for bit.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = (b * b if b_squared is None else b_squared) - (4.0 * a if four_a is None else four_a) * c
        q = np.sqrt(np.maximum(disc, 0.0))
        np.copysign(q, b, out=q)
        q += b
        q *= -0.5
        r1 = q / a
        r2 = np.divide(c, q, out=q)
        np.copyto(r1, np.inf, where=~(r1 > 0))  # NaN compares False -> inf
        np.copyto(r2, np.inf, where=~(r2 > 0))
        np.minimum(r1, r2, out=r1)
        np.copyto(r1, np.inf, where=~(disc >= 0))
    return r1


def time_to_line_crossing(
    lateral_m: np.ndarray,
    heading_error_rad: np.ndarray,
    heading_error_rate_radps: np.ndarray,
    speed_mps: np.ndarray,
    lane_width_m: float = 3.6,
    car_width_m: float = 1.8,
    cap_s: float = 20.0,
) -> np.ndarray:
    """Time to line crossing [s] per sample: when a car edge would reach a lane edge.

    Formulation (Godthelp, Milgram & Blaauw 1984; van Winsum, Brookhuis & de Waard 2000):
    the current heading error psi_e and the current rate at which it changes (i.e. the car's
    path curvature relative to the road curvature) are held constant, and the car's lateral
    offset is predicted to second order,

        y(tau) = y0 + V sin(psi_e) tau + 1/2 V cos(psi_e) psi_e' tau^2.

    The car's left edge (y + w_car / 2) reaches the left lane edge (+w_lane / 2) when
    y(tau) - y0 = d_left = (w_lane - w_car) / 2 - y0; the right edge reaches the right lane
    edge when y(tau) - y0 = -d_right, d_right = (w_lane - w_car) / 2 + y0. TLC is the smallest
    positive root of either equation; 0 when a car edge is already over a lane edge; ``cap_s``
    when there is no crossing or it is further away than ``cap_s``.

    On a straight road with a straight path the prediction is exact (TLC = d / (V sin psi_e));
    on a constant-curvature path it is the usual parabolic approximation of the arc.

    Examples
    --------
    >>> tlc = time_to_line_crossing([0.0], [0.02], [0.0], [22.22])
    >>> round(float(tlc[0]), 4)  # 0.9 m margin / (22.22 m/s * sin 0.02)
    2.0253
    """
    psi = np.asarray(heading_error_rad, dtype=float)
    v = np.asarray(speed_mps, dtype=float)
    return time_to_line_crossing_from_rates(lateral_m, v * np.sin(psi), v * np.cos(psi), heading_error_rate_radps,
                                            lane_width_m, car_width_m, cap_s)


def time_to_line_crossing_from_rates(
    lateral_m: np.ndarray,
    lateral_rate_mps: np.ndarray,
    along_rate_mps: np.ndarray,
    heading_error_rate_radps: np.ndarray,
    lane_width_m: float = 3.6,
    car_width_m: float = 1.8,
    cap_s: float = 20.0,
) -> np.ndarray:
    """:func:`time_to_line_crossing` from the car's rates in road coordinates.

    V sin(psi_e) = y' and V cos(psi_e) = s' (1 - kappa y) (:class:`FrenetKinematics`'s
    ``lateral_rate_mps`` and ``along_rate_mps``), so with them the prediction

        y(tau) - y0 = y' tau + 1/2 s' (1 - kappa y) psi_e' tau^2

    needs no sine or cosine (the per-sample TLC of a whole dataset is a third cheaper). The same
    margins, roots and cap as :func:`time_to_line_crossing`, which calls this function.

    Examples
    --------
    >>> tlc = time_to_line_crossing_from_rates([0.0], [22.22 * np.sin(0.02)], [22.22 * np.cos(0.02)], [0.0])
    >>> round(float(tlc[0]), 4)
    2.0253
    """
    y0 = np.asarray(lateral_m, dtype=float)
    psi_dot = np.asarray(heading_error_rate_radps, dtype=float)
    half_margin = (lane_width_m - car_width_m) / 2.0
    d_left = half_margin - y0
    d_right = half_margin + y0
    a = 0.5 * np.asarray(along_rate_mps, dtype=float) * psi_dot
    b = np.asarray(lateral_rate_mps, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):  # as inside _first_positive_root
        shared = {"b_squared": b * b, "four_a": 4.0 * a}
    tlc = np.fmin(_first_positive_root(a, b, -d_left, **shared), _first_positive_root(a, b, d_right, **shared))
    tlc = np.where((d_left <= 0) | (d_right <= 0), 0.0, tlc)
    return np.minimum(tlc, cap_s)


# --------------------------------------------------------------------------------------------
# Lateral position
# --------------------------------------------------------------------------------------------
def sd_lateral_position(lateral_m: np.ndarray, axis: int = -1, starts: np.ndarray | None = None) -> np.ndarray | float:
    """Standard deviation of lateral position, SDLP [m] (SAE J2944), sample SD (n - 1).

    NaN entries (padding of shorter windows) are ignored. With ``starts``, one SD per segment
    of a 1-D signal of segments laid end to end (as :func:`lane_exceedances`): two passes,
    numpy.nanstd's formula per segment.

    Examples
    --------
    >>> float(sd_lateral_position([0.0, 1.0, 2.0]))
    1.0
    >>> sd_lateral_position([0.0, 1.0, 2.0, 5.0, np.nan, 7.0], starts=[0, 3]).tolist()
    [1.0, 1.4142135623730951]
    """
    values = np.asarray(lateral_m, dtype=float)
    if starts is None:
        return np.nanstd(values, axis=axis, ddof=1)
    starts = np.asarray(starts, dtype=np.int64)
    finite = np.isfinite(values)
    n = np.add.reduceat(finite, starts)
    lengths = np.diff(np.append(starts, values.size))
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.add.reduceat(np.where(finite, values, 0.0), starts) / n
        dev = np.where(finite, values - np.repeat(mean, lengths), 0.0)
        return np.sqrt(np.add.reduceat(dev * dev, starts) / (n - 1))
