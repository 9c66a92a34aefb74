"""Rule-based trajectory classes of Barendswaard et al. (2019), METHOD.md section 4.

Each curve is classified from the lateral position in its curve phase. The lateral offset is
first turned towards the inside of the curve, ``u = +lateral`` in a left curve and
``u = -lateral`` in a right curve, so that one rule serves both directions: the car is on the
*inner* side when ``u > band``, on the *outer* side when ``u < -band``, in the *band* otherwise.

* **Entry side**: the side at curve start. A car in the band at curve start
  (``classify.band_entry``, **choice**, METHOD.md section 4): ``first_side_left`` (default)
  gets as entry side the side where it first leaves the band (reason ``entry_from_band``);
  ``literal_table`` (the thesis's table read literally: entry "in band" is class 4) is class 4
  (reason ``entry_in_band``) unless it later crosses the band from one side to the other,
  then it is classed as with ``first_side_left``. A car that never leaves the band in the
  curve phase is class 4 under both.
* **Transitions**: the number of changes between the inner and the outer side within the
  curve phase; visits to the band in between are ignored, so dipping into the band and leaving
  it on the same side is no transition.
* Class from (entry side, transitions):

  ========  ===========  =============  ==========
  entry     0            1              2 or more
  ========  ===========  =============  ==========
  outer     5 biased     2 curve        1 severe
            outer        cutting        curve cutting
  inner     3 biased     6 counter      7 severe counter
            inner        curve cutting  curve cutting
  ========  ===========  =============  ==========

  Because an entry from the band is mapped to the side it first leaves to, every combination
  falls in this table (e.g. band -> outer -> inner is class 2), and class 4 means "never left
  the band" (or, with ``literal_table``, "entered in the band and never crossed it").
  **3 or more transitions** (``classify.many_transitions``, **choice**: the thesis's table
  has the severe classes for 2): ``severe_class`` (default) class 1 / 7 as for 2;
  ``unclassified`` class 0 with reason ``many_transitions`` (entry side and count kept).

**Hysteresis.** A Schmitt trigger decides the side: from the band the car is on a side once
``|u| > band + h/2``; from a side it is back in the band once ``|u| < band - h/2``
(``h = hysteresis_m``); in between it keeps its previous state. Millimetre noise around a band
edge therefore neither creates a side visit that the car did not make nor flips the entry
state. The trigger is run from ``lead_in_s`` before curve start so that its state at curve
start is known; a first sample inside the hysteresis zone counts as in the band (it has not
clearly left it).

**Unclassified (class 0)**, with a reason: ``incomplete_window`` (the segment's windows are not
inside the log), ``no_samples``, ``nan_samples`` (NaN lateral in the curve phase),
``time_gap`` (a step between curve-phase samples longer than ``max_sample_gap_s``),
``off_road`` (|lateral| beyond the off-road limit somewhere in the curve phase). For these
``entry_side`` is ``none`` and ``transitions`` is -1. With ``many_transitions: unclassified``
also ``many_transitions`` (entry side and transition count kept).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.road.geometry import DIRECTION_SIGN

INNER, BAND, OUTER = 1, 0, -1
SIDE_NAME = {INNER: "inner", BAND: "band", OUTER: "outer"}

#: readings of ``classify.band_entry`` and ``classify.many_transitions``
BAND_ENTRIES = ("first_side_left", "literal_table")
MANY_TRANSITIONS = ("severe_class", "unclassified")

#: (entry side, min(transitions, 2)) -> class
CLASS_TABLE = {
    (OUTER, 0): 5, (OUTER, 1): 2, (OUTER, 2): 1,
    (INNER, 0): 3, (INNER, 1): 6, (INNER, 2): 7,
}
CLASS_NAMES = {
    0: "unclassified",
    1: "severe curve cutting",
    2: "curve cutting",
    3: "biased inner",
    4: "centreline",
    5: "biased outer",
    6: "counter curve cutting",
    7: "severe counter curve cutting",
}


class CurveClass(NamedTuple):
    entry_side: str  # inner / outer / band (class 4) / none (class 0)
    transitions: int  # -1 when unclassified
    cls: int  # 0..7
    reason: str


def inward_offset(lateral_m: np.ndarray, direction: str) -> np.ndarray:
    """Lateral offset towards the inside of the curve [m] (positive = inner side)."""
    try:
        sign = DIRECTION_SIGN[direction]
    except KeyError:
        raise PipelineError(f"curve direction {direction!r} is not left/right", column="direction") from None
    return sign * np.asarray(lateral_m, dtype=float)


def band_states(inward_m: np.ndarray, band_m: float, hysteresis_m: float = 0.0) -> np.ndarray:
    """Side of the band at every sample (+1 inner, 0 band, -1 outer) through a Schmitt trigger.

    Thresholds ``band_m +- hysteresis_m/2``; between them a sample keeps the state of the
    previous sample; a first sample in that zone (or NaN) is in the band. NaN samples keep
    the previous state too (the caller decides whether NaNs make a curve unclassifiable).
    """
    u = np.asarray(inward_m, dtype=float)
    if u.size == 0:
        return np.zeros(0, dtype=np.int8)
    hi = band_m + hysteresis_m / 2
    lo = band_m - hysteresis_m / 2
    with np.errstate(invalid="ignore"):
        event = np.full(u.size, np.nan)
        event[np.abs(u) < lo] = BAND
        event[u > hi] = INNER
        event[u < -hi] = OUTER
    if np.isnan(event[0]):
        # no history: a start inside the hysteresis zone has not clearly left the band
        event[0] = BAND
    # forward fill: index of the last sample with a defined event
    last = np.maximum.accumulate(np.where(np.isnan(event), 0, np.arange(u.size)))
    return event[last].astype(np.int8)


def side_sequence(states: np.ndarray) -> np.ndarray:
    """The inner/outer sides visited, in order, with band visits and repeats removed."""
    sides = states[states != BAND]
    if sides.size == 0:
        return sides
    keep = np.concatenate([[True], sides[1:] != sides[:-1]])
    return sides[keep]


def classify_curve(
    lateral_m: np.ndarray,
    direction: str,
    band_m: float,
    hysteresis_m: float = 0.0,
    *,
    lead_in_lateral_m: np.ndarray | None = None,
    off_road_limit_m: float = np.inf,
    t_s: np.ndarray | None = None,
    max_sample_gap_s: float = np.inf,
    complete: bool = True,
    band_entry: str = "first_side_left",
    many_transitions: str = "severe_class",
) -> CurveClass:
    """Class (1..7, or 0 with a reason) of one curve from its curve-phase lateral samples.

    Parameters
    ----------
    lateral_m : lateral offset [m], positive left, of the curve-phase samples (first sample =
        curve start).
    direction : ``left`` or ``right``.
    band_m : half-width of the centreline band [m].
    hysteresis_m : width of the hysteresis zone around each band edge [m].
    lead_in_lateral_m : samples just before curve start that initialise the trigger; only the
        samples after its last NaN are used.
    off_road_limit_m : |lateral| above which the car is off the road [m].
    t_s : sample times of ``lateral_m`` [s], to detect missing samples.
    max_sample_gap_s : longest allowed step of ``t_s`` [s].
    complete : False when the segment's windows are not inside the log.
    band_entry : ``first_side_left`` or ``literal_table`` (a band entry without a crossing is class 4).
    many_transitions : ``severe_class`` (3+ transitions are class 1 / 7) or ``unclassified`` (class 0).

    Returns
    -------
    CurveClass(entry_side, transitions, cls, reason)

    Examples
    --------
    A left curve entered on the outside that crosses once to the inside (curve cutting):

    >>> classify_curve(np.array([-0.3, -0.2, 0.0, 0.2, 0.3]), "left", 0.1)
    CurveClass(entry_side='outer', transitions=1, cls=2, reason='ok')

    Entering in the band and leaving it to the outside, never crossing:

    >>> classify_curve(np.array([0.0, -0.2, -0.3]), "left", 0.1)
    CurveClass(entry_side='outer', transitions=0, cls=5, reason='entry_from_band')
    >>> classify_curve(np.array([0.0, -0.2, -0.3]), "left", 0.1, band_entry="literal_table")
    CurveClass(entry_side='band', transitions=0, cls=4, reason='entry_in_band')
    """
    if band_entry not in BAND_ENTRIES:
        raise PipelineError(f"unknown band entry reading {band_entry!r}", column="classify.band_entry",
                            hint=f"use one of {', '.join(BAND_ENTRIES)}")
    if many_transitions not in MANY_TRANSITIONS:
        raise PipelineError(f"unknown many-transitions reading {many_transitions!r}", column="classify.many_transitions",
                            hint=f"use one of {', '.join(MANY_TRANSITIONS)}")
    lat = np.asarray(lateral_m, dtype=float)
    if not complete:
        return CurveClass("none", -1, 0, "incomplete_window")
    if lat.size == 0:
        return CurveClass("none", -1, 0, "no_samples")
    if np.isnan(lat).any():
        return CurveClass("none", -1, 0, "nan_samples")
    if t_s is not None and np.size(t_s) > 1 and float(np.max(np.diff(np.asarray(t_s, dtype=float)))) > max_sample_gap_s:
        return CurveClass("none", -1, 0, "time_gap")
    if float(np.max(np.abs(lat))) > off_road_limit_m:
        return CurveClass("none", -1, 0, "off_road")

    lead = np.zeros(0) if lead_in_lateral_m is None else np.asarray(lead_in_lateral_m, dtype=float)
    nan_at = np.flatnonzero(np.isnan(lead))
    if nan_at.size:
        lead = lead[nan_at[-1] + 1:]
    u = inward_offset(np.concatenate([lead, lat]), direction)
    states = band_states(u, band_m, hysteresis_m)[lead.size:]

    sides = side_sequence(states)
    if sides.size == 0:
        return CurveClass("band", 0, 4, "stays_in_band")
    entry = int(sides[0])
    transitions = int(sides.size - 1)
    if states[0] == BAND and transitions == 0 and band_entry == "literal_table":
        return CurveClass("band", 0, 4, "entry_in_band")
    if transitions >= 3 and many_transitions == "unclassified":
        return CurveClass(SIDE_NAME[entry], transitions, 0, "many_transitions")
    reason = "entry_from_band" if states[0] == BAND else "ok"
    return CurveClass(SIDE_NAME[entry], transitions, CLASS_TABLE[(entry, min(transitions, 2))], reason)


def off_road_limit_m(road_cfg: Any, cfg: Any) -> float:
    """|lateral| [m] beyond which the car is off the road: lane_width/2 + fraction * car_width."""
    return road_cfg.lane_width_m / 2 + cfg.off_road_car_fraction * road_cfg.car_width_m


def classify_run(df: pd.DataFrame, segments: pd.DataFrame, cfg: Any, off_road_limit: float = np.inf) -> pd.DataFrame:
    """Classify every curve of one run.

    Parameters
    ----------
    df : canonical run with ``t`` and ``lateral``.
    segments : the run's table from :func:`pipeline.segment.segment_run`.
    cfg : the ``classify`` section of params.
    off_road_limit : see :func:`off_road_limit_m`.

    Returns
    -------
    ``segments``' ``curve, direction, station_start, t_start, complete`` with
    ``entry_side, transitions, class, reason`` added; one row per segment row, none dropped.
    """
    return pd.DataFrame(classify_columns(df, segments, cfg, off_road_limit))


def classify_columns(df: Any, segments: Any, cfg: Any, off_road_limit: float = np.inf) -> dict[str, np.ndarray]:
    """:func:`classify_run` as a dict of column arrays; ``df`` and ``segments`` may be DataFrames
    or mappings of arrays (:func:`pipeline.segment.segment_columns`): the per-run stage builds no
    DataFrame per run."""
    for col in ("t", "lateral"):
        if col not in df:
            raise PipelineError("channel missing for classification", column=col, hint="classify canonical runs written by `hsc ingest`")
    t = np.asarray(df["t"], dtype=float)
    lateral = np.asarray(df["lateral"], dtype=float)
    # the segmentation's row ranges (pipeline.segment.phase_slices): curve = [i_curve_start, i_curve_end)
    starts = np.asarray(segments["i_curve_start"], dtype=np.int64)
    ends = np.asarray(segments["i_curve_end"], dtype=np.int64)
    t_start = np.asarray(segments["t_start"], dtype=float)
    direction = np.asarray(segments["direction"], dtype=object)
    complete = np.asarray(segments["complete"], dtype=bool)
    lead_starts = np.searchsorted(t, t_start - cfg.lead_in_s, side="left")
    results = []
    for j in range(starts.size):  # one iteration per curve, samples vectorised
        a, b = int(starts[j]), int(ends[j])
        results.append(classify_curve(
            lateral[a:b], direction[j], cfg.band_m, cfg.hysteresis_m,
            lead_in_lateral_m=lateral[int(lead_starts[j]):a] if cfg.lead_in_s > 0 else None,
            off_road_limit_m=off_road_limit, t_s=t[a:b], max_sample_gap_s=cfg.max_sample_gap_s,
            complete=bool(complete[j]), band_entry=cfg.band_entry, many_transitions=cfg.many_transitions,
        ))
    out = {c: np.asarray(segments[c]) for c in ("curve", "direction", "station_start", "t_start", "complete") if c in segments}
    out["entry_side"] = np.array([r.entry_side for r in results], dtype=object)
    out["transitions"] = np.array([r.transitions for r in results], dtype=int)
    out["class"] = np.array([r.cls for r in results], dtype=int)
    out["reason"] = np.array([r.reason for r in results], dtype=object)
    return out
