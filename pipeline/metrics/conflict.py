"""Conflict between driver and controller torque (METHOD.md section 7).

Thesis definition: a sample is in conflict when driver and controller push the wheel in
opposite directions and the driver's torque is large enough to be felt,

    O(t) = 1  if  T_dr(t) * T_hsc(t) < 0  and  |T_dr(t)| > w * max_window |T_hsc|,

with w = 0.1 (a Weber fraction) and the maximum taken over the analysed window (a curve's
prepositioning + curve phase). Conflict time [%] = 100 * mean(O) over a phase; conflict torque
[Nm] = mean |T_hsc - T_dr| over the conflict samples (0 when there are none), reported beside
the mean over all samples of the phase.

The thesis tried other definitions (its Appendix E); they are registered by name in
:data:`DEFINITIONS` and selected with ``metrics.conflict_definition``. See docs/metrics.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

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


# --------------------------------------------------------------------------------------------
# Named conflict definitions on a curve's window (prepositioning + curve phase)
# --------------------------------------------------------------------------------------------
# Every definition works on 2-D arrays, one row per curve window and one column per sample
# (shorter windows padded with NaN), so that all curves of a run -- or of many runs -- are
# evaluated in one vectorised pass.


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

    @property
    def valid(self) -> np.ndarray:
        return self.prep | self.curve


@dataclass(frozen=True)
class ConflictParams:
    """Parameters the definitions read (the ``metrics`` section of params.yaml)."""

    weber_fraction: float = 0.1
    curve_threshold_fraction: float = 0.2


@dataclass(frozen=True)
class ConflictIndicator:
    """O(t) of a definition and the torque the driver is in conflict with.

    Conflict torque = mean |opponent - T_driver| over the conflict samples.
    """

    mask: np.ndarray
    opponent: np.ndarray


def _window_max_abs(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
    return np.max(np.where(valid, np.abs(values), 0.0), axis=-1, keepdims=True)


def _phase_mean_abs(values: np.ndarray, phase: np.ndarray) -> np.ndarray:
    n = phase.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(phase, np.abs(values), 0.0).sum(axis=-1, keepdims=True) / n


def conflict_thesis(w: WindowTorques, p: ConflictParams) -> ConflictIndicator:
    """Thesis (METHOD.md section 7): T_dr T_hsc < 0 and |T_dr| > w max_window |T_hsc|.

    The maximum is over the curve's prepositioning + curve window (both phases share it).
    Opponent: T_hsc.
    """
    mask = thesis_conflict_mask(w.driver, w.hsc, p.weber_fraction, _window_max_abs(w.hsc, w.valid)) & w.valid
    return ConflictIndicator(mask, w.hsc)


def rescaled_feedforward(w: WindowTorques) -> np.ndarray:
    """T_ff rescaled to the driver torque's range over the window.

    T_ff~(t) = T_ff(t) * max_window |T_dr| / max_window |T_ff| (0 where T_ff is 0 over the
    whole window). The scaling keeps zero and sign, so "the feedforward asks for no torque"
    maps to "the driver applies none" and only the *shape* of the two torques is compared.
    """
    valid = w.valid
    max_dr = _window_max_abs(w.driver, valid)
    max_ff = _window_max_abs(w.ff, valid)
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
    mask = (gap > p.weber_fraction * _window_max_abs(w.driver, w.valid)) & w.valid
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
    prep_level = _phase_mean_abs(w.driver, w.prep)
    above = np.abs(w.driver) > (1.0 + p.curve_threshold_fraction) * np.nan_to_num(prep_level, nan=0.0)
    mask = base.mask & (w.prep | (w.curve & above))
    return ConflictIndicator(mask, w.hsc)


def conflict_feedback(w: WindowTorques, p: ConflictParams) -> ConflictIndicator:
    """Driver opposing the feedback torque: T_dr T_fb < 0 and |T_dr| > w max_window |T_fb|.

    The feedback (SoHF) torque is the part of the controller that corrects a deviation from
    the HCR, i.e. the part the driver feels pushing back; feedforward corrections the driver
    does not feel do not count. Opponent: T_fb.
    """
    mask = thesis_conflict_mask(w.driver, w.fb, p.weber_fraction, _window_max_abs(w.fb, w.valid)) & w.valid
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


def phase_conflict(indicator: ConflictIndicator, driver: np.ndarray, phase: np.ndarray) -> dict[str, np.ndarray]:
    """Conflict time [%], conflict torque [Nm] and conflict torque over all samples per window row.

    conflict_time_pct = 100 * (number of conflict samples in the phase) / (samples in the phase);
    conflict_torque_nm = mean |opponent - T_dr| over the phase's conflict samples (0 if none);
    conflict_torque_all_nm = the same mean over all samples of the phase.
    Rows whose phase is empty get NaN.
    """
    phase = np.asarray(phase, dtype=bool)
    mask = indicator.mask & phase
    diff = np.abs(indicator.opponent - driver)
    n_phase = phase.sum(axis=-1)
    n_conf = mask.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        time_pct = np.where(n_phase > 0, 100.0 * n_conf / n_phase, np.nan)
        torque = np.where(n_conf > 0, np.where(mask, diff, 0.0).sum(axis=-1) / n_conf, 0.0)
        torque = np.where(n_phase > 0, torque, np.nan)
        torque_all = np.where(n_phase > 0, np.where(phase, diff, 0.0).sum(axis=-1) / n_phase, np.nan)
    return {"conflict_time_pct": time_pct, "conflict_torque_nm": torque, "conflict_torque_all_nm": torque_all}
