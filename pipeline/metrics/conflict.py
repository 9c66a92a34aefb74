"""Conflict between driver and controller torque (METHOD.md section 7).

Thesis definition: a sample is in conflict when driver and controller push the wheel in
opposite directions and the driver's torque is large enough to be felt,

    O(t) = 1  if  T_dr(t) * T_hsc(t) < 0  and  |T_dr(t)| > w * max_window |T_hsc|,

with w = 0.1 (a Weber fraction) and the maximum taken over the analysed window:
``metrics.conflict_max_window`` = ``curve_window`` (default, **choice**: the curve's
prepositioning + curve phase) or ``run`` (the whole run, the thesis's "percentage of time of
the trial"). Conflict time [%] = 100 * mean(O) over a phase. Conflict torque [Nm]
(``metrics.conflict_torque``, **choice**): ``mean_in_conflict`` (default) = mean |T_hsc - T_dr|
over the conflict samples (0 when there are none), or ``time_weighted`` = mean of
O(t) |T_hsc - T_dr| over all samples of the phase. ``conflict_torque_all_nm``, the mean
|T_hsc - T_dr| over all samples whether in conflict or not, is reported beside them; it is
**not a conflict measure** (it counts agreement too).

The thesis tried other definitions (its Appendix E); they are registered by name in
:data:`DEFINITIONS` and selected with ``metrics.conflict_definition``. See docs/metrics.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pipeline.errors import PipelineError


def thesis_conflict_mask(
    torque_driver: np.ndarray,
    torque_hsc: np.ndarray,
    weber_fraction: float = 0.1,
    window_max_hsc: float | None = None,
) -> np.ndarray:
    """Boolean conflict indicator O(t) of the thesis definition.

    ``window_max_hsc`` is max|T_hsc| over the analysed window; by default the max over the
    given samples. It may also be an array broadcastable against the torques (one maximum
    per row of 2-D window arrays).
    """
    td = np.asarray(torque_driver, dtype=float)
    th = np.asarray(torque_hsc, dtype=float)
    if window_max_hsc is None:
        window_max_hsc = float(np.max(np.abs(th))) if th.size else 0.0
    return (td * th < 0) & (np.abs(td) > weber_fraction * window_max_hsc)


def conflict_summary(mask: np.ndarray, torque_driver: np.ndarray, torque_hsc: np.ndarray,
                     torque: str = "mean_in_conflict") -> dict[str, float]:
    """Conflict time [%], conflict torque (``torque`` as in :func:`phase_conflict`) and the mean
    |T_hsc - T_dr| over all samples (not a conflict measure) [Nm] of one interval."""
    mask = np.asarray(mask, dtype=bool)
    diff = np.abs(np.asarray(torque_hsc, dtype=float) - np.asarray(torque_driver, dtype=float))
    n = mask.size
    if torque == "time_weighted":
        conflict_torque = float(np.where(mask, diff, 0.0).mean()) if n else float("nan")
    else:
        conflict_torque = float(diff[mask].mean()) if mask.any() else 0.0
    return {
        "conflict_time_pct": 100.0 * float(mask.mean()) if n else float("nan"),
        "conflict_torque_nm": conflict_torque,
        "conflict_torque_all_nm": float(diff.mean()) if n else float("nan"),
    }


# --------------------------------------------------------------------------------------------
# Named conflict definitions on a curve's window (prepositioning + curve phase)
# --------------------------------------------------------------------------------------------
# Every definition is elementwise, plus two reductions over a window that the layout of its
# samples provides (WindowTorques.window_max_abs, prep_mean_abs): here 2-D arrays, one row per
# curve window and one column per sample (shorter windows padded with NaN), so that all curves
# of a run -- or of many runs -- are evaluated in one vectorised pass; the curve metrics lay
# the windows end to end instead (pipeline.metrics.layout.FlatWindowTorques).


@dataclass(frozen=True)
class WindowTorques:
    """Torques of curve windows, shape (n_windows, n_samples), NaN-padded.

    ``prep`` / ``curve`` mark the samples of the prepositioning and of the curve phase; a
    padded sample is in neither.
    """

    driver: np.ndarray
    hsc: np.ndarray
    ff: np.ndarray
    fb: np.ndarray
    prep: np.ndarray
    curve: np.ndarray
    #: max |T_hsc| and max |T_fb| over each window's whole run (scalar or (n_windows, 1));
    #: needed by ``max_window="run"`` only
    run_max_hsc: np.ndarray | float | None = None
    run_max_fb: np.ndarray | float | None = None
    #: results computed once for every definition that asks (the window maxima of the torques
    #: above; the thesis indicator, which appendix_e_threshold refines)
    memo: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def valid(self) -> np.ndarray:
        return self.prep | self.curve

    def window_max_abs(self, values: np.ndarray) -> np.ndarray:
        """max |values| over each window's samples, broadcastable against ``values``."""
        own = next((name for name in ("driver", "hsc", "ff", "fb") if getattr(self, name) is values), None)
        if own is None:
            return self._window_max_abs(values)
        key = ("window_max_abs", own)
        if key not in self.memo:
            self.memo[key] = self._window_max_abs(values)
        return self.memo[key]

    def _window_max_abs(self, values: np.ndarray) -> np.ndarray:
        return np.max(np.where(self.valid, np.abs(values), 0.0), axis=-1, keepdims=True)

    def prep_mean_abs(self, values: np.ndarray) -> np.ndarray:
        """mean |values| over each window's prepositioning samples (NaN where it has none),
        broadcastable against ``values``."""
        n = self.prep.sum(axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.prep, np.abs(values), 0.0).sum(axis=-1, keepdims=True) / n

    def per_window(self, run_max: np.ndarray | float) -> np.ndarray:
        """A value per window (a scalar or one per window), broadcastable against the torques."""
        value = np.asarray(run_max, dtype=float)
        return np.broadcast_to(value, (self.driver.shape[0], 1)) if self.driver.ndim == 2 else value


@dataclass(frozen=True)
class ConflictParams:
    """Parameters the definitions read (the ``metrics`` section of params.yaml)."""

    weber_fraction: float = 0.1
    curve_threshold_fraction: float = 0.2
    #: where max|T_hsc| (max|T_fb| of ``feedback``) of the Weber threshold is taken: the
    #: curve's window (``curve_window``) or its whole run (``run``)
    max_window: str = "curve_window"
    #: what ``conflict_torque_nm`` holds: ``mean_in_conflict`` or ``time_weighted``
    torque: str = "mean_in_conflict"


MAX_WINDOWS = ("curve_window", "run")
CONFLICT_TORQUES = ("mean_in_conflict", "time_weighted")


@dataclass(frozen=True)
class ConflictIndicator:
    """O(t) of a definition and the torque the driver is in conflict with.

    Conflict torque = mean |opponent - T_driver| over the conflict samples.
    """

    mask: np.ndarray
    opponent: np.ndarray


def _threshold_max(values: np.ndarray, run_max, w: WindowTorques, p: ConflictParams, name: str) -> np.ndarray:
    """max |values| of the Weber threshold: over each window, or over each window's run."""
    if p.max_window == "curve_window":
        return w.window_max_abs(values)
    if p.max_window != "run":
        raise PipelineError(f"unknown conflict max window {p.max_window!r}", column="metrics.conflict_max_window",
                            hint=f"use one of {', '.join(MAX_WINDOWS)}")
    if run_max is None:
        raise PipelineError(f"max|{name}| over the run is not known for these windows", column="metrics.conflict_max_window",
                            hint="lay the windows out with pipeline.metrics.layout.window_torques, which records it")
    return w.per_window(run_max)


def conflict_thesis(w: WindowTorques, p: ConflictParams) -> ConflictIndicator:
    """Thesis (METHOD.md section 7): T_dr T_hsc < 0 and |T_dr| > w max_window |T_hsc|.

    The maximum is over the curve's prepositioning + curve window (both phases share it), or
    over the whole run with ``p.max_window = "run"``. Opponent: T_hsc.
    """
    key = ("thesis", p)
    if key not in w.memo:
        mask = thesis_conflict_mask(w.driver, w.hsc, p.weber_fraction, _threshold_max(w.hsc, w.run_max_hsc, w, p, "T_hsc")) & w.valid
        w.memo[key] = ConflictIndicator(mask, w.hsc)
    return w.memo[key]


def rescaled_feedforward(w: WindowTorques) -> np.ndarray:
    """T_ff rescaled to the driver torque's range over the window.

    T_ff~(t) = T_ff(t) * max_window |T_dr| / max_window |T_ff| (0 where T_ff is 0 over the
    whole window). The scaling keeps zero and sign, so "the feedforward asks for no torque"
    maps to "the driver applies none" and only the *shape* of the two torques is compared.
    """
    max_dr = w.window_max_abs(w.driver)
    max_ff = w.window_max_abs(w.ff)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(max_ff > 0, max_dr / max_ff, 0.0)
    return w.ff * scale


def conflict_appendix_e_area(w: WindowTorques, p: ConflictParams) -> ConflictIndicator:
    """Appendix E (a): driver torque away from the feedforward torque rescaled to its range.

    With T_ff~ from :func:`rescaled_feedforward`, the area between the curves over a phase is
    A = integral |T_dr - T_ff~| dt (= conflict torque over all samples x phase duration).
    A sample counts as conflict when the gap is perceptible on the driver's own scale:
    |T_dr(t) - T_ff~(t)| > w * max_window |T_dr|. Opponent: T_ff~.
    """
    ff_scaled = rescaled_feedforward(w)
    gap = np.abs(w.driver - ff_scaled)
    mask = (gap > p.weber_fraction * w.window_max_abs(w.driver)) & w.valid
    return ConflictIndicator(mask, ff_scaled)


def conflict_appendix_e_threshold(w: WindowTorques, p: ConflictParams) -> ConflictIndicator:
    """Appendix E (b): thesis definition, plus a driver-torque threshold in the curve phase.

    In the curve phase a sample counts only when additionally
    |T_dr(t)| > (1 + f) * mean_prep |T_dr|, f = ``curve_threshold_fraction`` (0.2): the mean
    absolute driver torque of the curve's prepositioning phase is the (constant) level the
    driver holds before the curve. The prepositioning phase is as in the thesis definition.
    Opponent: T_hsc.
    """
    base = conflict_thesis(w, p)
    prep_level = w.prep_mean_abs(w.driver)
    above = np.abs(w.driver) > (1.0 + p.curve_threshold_fraction) * np.nan_to_num(prep_level, nan=0.0)
    mask = base.mask & (w.prep | (w.curve & above))
    return ConflictIndicator(mask, w.hsc)


def conflict_feedback(w: WindowTorques, p: ConflictParams) -> ConflictIndicator:
    """Driver opposing the feedback torque: T_dr T_fb < 0 and |T_dr| > w max_window |T_fb|.

    The feedback (SoHF) torque is the part of the controller that corrects a deviation from
    the HCR, i.e. the part the driver feels pushing back; feedforward corrections the driver
    does not feel do not count. The maximum follows ``p.max_window`` as in the thesis
    definition. Opponent: T_fb.
    """
    mask = thesis_conflict_mask(w.driver, w.fb, p.weber_fraction, _threshold_max(w.fb, w.run_max_fb, w, p, "T_fb")) & w.valid
    return ConflictIndicator(mask, w.fb)


ConflictDefinition = Callable[[WindowTorques, ConflictParams], ConflictIndicator]

#: Conflict definitions by name (``metrics.conflict_definition``).
DEFINITIONS: dict[str, ConflictDefinition] = {
    "thesis": conflict_thesis,
    "appendix_e_area": conflict_appendix_e_area,
    "appendix_e_threshold": conflict_appendix_e_threshold,
    "feedback": conflict_feedback,
}


def get_definition(name: str) -> ConflictDefinition:
    """The definition called ``name``; a PipelineError listing the valid names otherwise."""
    try:
        return DEFINITIONS[name]
    except KeyError:
        raise PipelineError(
            f"unknown conflict definition {name!r}",
            column="metrics.conflict_definition",
            hint=f"use one of {', '.join(DEFINITIONS)}",
        ) from None


def phase_conflict(indicator: ConflictIndicator, driver: np.ndarray, phase: np.ndarray,
                   torque: str = "mean_in_conflict") -> dict[str, np.ndarray]:
    """Conflict time [%], conflict torque [Nm] and mean torque difference per window row.

    With N = samples of the phase, C = its conflict samples, d(t) = |opponent - T_dr|:

    * conflict_time_pct = 100 |C| / N;
    * conflict_torque_nm: ``torque="mean_in_conflict"`` (default) sum_C d / |C| (0 if C is
      empty); ``torque="time_weighted"`` sum_C d / N = mean of O(t) d(t) over the phase
      (= mean_in_conflict x conflict time / 100);
    * conflict_torque_all_nm = sum d / N over all samples of the phase -- not a conflict
      measure (agreeing samples count too).

    Rows whose phase is empty get NaN.

    Examples
    --------
    >>> import numpy as np
    >>> ind = ConflictIndicator(np.array([[True, False, True, False]]), np.array([[2.0, 2.0, 2.0, 2.0]]))
    >>> driver, phase = np.array([[-1.0, 1.0, -2.0, 1.5]]), np.ones((1, 4), bool)
    >>> {k: float(v[0]) for k, v in phase_conflict(ind, driver, phase).items()}  # d = 3, 1, 4, 0.5
    {'conflict_time_pct': 50.0, 'conflict_torque_nm': 3.5, 'conflict_torque_all_nm': 2.125}
    >>> float(phase_conflict(ind, driver, phase, "time_weighted")["conflict_torque_nm"][0])  # (3 + 4) / 4
    1.75
    """
    phase = np.asarray(phase, dtype=bool)
    mask = indicator.mask & phase
    diff = np.abs(indicator.opponent - driver)
    return conflict_columns(phase.sum(axis=-1), mask.sum(axis=-1), np.where(mask, diff, 0.0).sum(axis=-1),
                            np.where(phase, diff, 0.0).sum(axis=-1), torque)


def conflict_columns(n_phase: np.ndarray, n_conflict: np.ndarray, diff_in_conflict: np.ndarray, diff_total: np.ndarray,
                     torque: str = "mean_in_conflict") -> dict[str, np.ndarray]:
    """:func:`phase_conflict`'s columns from its sums per phase: N, |C|, sum_C d and sum d."""
    if torque not in CONFLICT_TORQUES:
        raise PipelineError(f"unknown conflict torque {torque!r}", column="metrics.conflict_torque",
                            hint=f"use one of {', '.join(CONFLICT_TORQUES)}")
    with np.errstate(invalid="ignore", divide="ignore"):
        time_pct = np.where(n_phase > 0, 100.0 * n_conflict / n_phase, np.nan)
        if torque == "mean_in_conflict":
            value = np.where(n_conflict > 0, diff_in_conflict / n_conflict, 0.0)
        else:
            value = diff_in_conflict / n_phase
        value = np.where(n_phase > 0, value, np.nan)
        torque_all = np.where(n_phase > 0, diff_total / n_phase, np.nan)
    return {"conflict_time_pct": time_pct, "conflict_torque_nm": value, "conflict_torque_all_nm": torque_all}
