"""Checks of a raw log, each raising a PipelineError that names the file, channel or row.

Row numbers are 1-based data rows (the header of a CSV is not counted; row 1 is the first
sample), as everywhere in the pipeline.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.schema import DERIVABLE, HAPTIC_REQUIRED, MANUAL_REQUIRED, median_time_step_s

_MAP_HINT = "map it in ingest.columns of params.yaml: {channel: {column: <name in the log>, unit: <unit>}}"


def required_channels(haptic: bool) -> tuple[str, ...]:
    return MANUAL_REQUIRED + (HAPTIC_REQUIRED if haptic else ())


def check_required(present: Iterable[str], haptic: bool, source_column: dict[str, str], available: list[str], file: str) -> list[str]:
    """The required channels that must be derived from x, y and the road; error if impossible.

    ``present``: canonical channels found in the log; ``source_column``: channel -> raw
    column name it is read from.
    """
    present = set(present)
    has_xy = {"x", "y"} <= present
    missing, derive = [], []
    for ch in required_channels(haptic):
        if ch in present:
            continue
        if ch in ("station", "lateral") and has_xy:
            derive.append(ch)
        elif ch == "curvature" and ("station" in present or has_xy):
            derive.append(ch)
        else:
            missing.append(ch)
    if missing:
        described = ", ".join(
            f"{ch} (looked for column '{source_column[ch]}')" + (" (derivable from x, y)" if ch in DERIVABLE else "")
            for ch in missing
        )
        kind = "haptic (day-2 condition)" if haptic else "manual"
        shown = ", ".join(available[:30]) + (" ..." if len(available) > 30 else "")
        raise PipelineError(
            f"missing channel(s) of a {kind} run: {described}; columns in the file: {shown}",
            file=file, column=missing[0], hint=_MAP_HINT,
        )
    return derive


def as_numeric(values: np.ndarray, channel: str, file: str) -> np.ndarray:
    """Float values; a cell that is neither a number nor empty/NaN is an error naming its row."""
    if values.dtype.kind in "fiub":
        return values.astype(float, copy=False)
    text = pd.Series(values, dtype=object)
    numbers = pd.to_numeric(text, errors="coerce")
    bad = numbers.isna() & text.notna() & (text.astype(str).str.strip() != "")
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        n_bad = int(bad.sum())
        raise PipelineError(
            f"non-numeric value {text.iloc[i]!r}" + (f" ({n_bad} such cells)" if n_bad > 1 else ""),
            file=file, row=i + 1, column=channel,
            hint="fix or blank the cell in the export (blank cells are treated as missing samples)",
        )
    return numbers.to_numpy(dtype=float)


def check_lengths(columns: dict[str, np.ndarray], file: str) -> int:
    lengths = {ch: v.size for ch, v in columns.items()}
    n = lengths.get("t", max(lengths.values()))
    wrong = {ch: m for ch, m in lengths.items() if m != n}
    if wrong:
        ch, m = next(iter(wrong.items()))
        raise PipelineError(
            f"channel has {m} samples but t has {n} (truncated log?)", file=file, column=ch,
            hint="every channel of a log must have one value per time sample; re-export the log",
        )
    if n == 0:
        raise PipelineError("the log has no samples", file=file, hint="re-export the log from the simulator")
    return n


def check_time(t: np.ndarray, file: str) -> None:
    """t complete and strictly increasing; the first offending row is named."""
    missing = np.flatnonzero(~np.isfinite(t))
    if missing.size:
        raise PipelineError(
            f"time is missing in {missing.size} row(s), first at row {missing[0] + 1}", file=file,
            row=int(missing[0]) + 1, column="t", hint="every sample needs a time stamp; re-export the log",
        )
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0]) + 1  # index of the sample whose time does not exceed its predecessor's
        what = "duplicated time" if step[bad[0]] == 0 else "time decreases"
        raise PipelineError(
            f"{what}: t = {t[i]:.6g} at row {i + 1} after t = {t[i - 1]:.6g} at row {i} "
            f"({bad.size} such row(s)); t must be strictly increasing",
            file=file, row=i + 1, column="t",
            hint="remove duplicated samples or concatenated runs from the export",
        )


def check_sample_rate(t_s: np.ndarray, declared_hz: float, tolerance: float, file: str) -> float:
    """Median sampling rate [Hz]; error if it is off the declared one by more than ``tolerance``."""
    if t_s.size < 2:
        raise PipelineError("the log has fewer than 2 samples", file=file, hint="re-export the log")
    rate = 1.0 / median_time_step_s(t_s)
    if abs(rate - declared_hz) > tolerance * declared_hz:
        raise PipelineError(
            f"median sampling rate {rate:.4g} Hz, but {declared_hz:g} Hz is declared (ingest.sample_rate_hz)",
            file=file, column="t",
            hint="check the time unit of t in ingest.columns (s vs ms), or set ingest.sample_rate_hz",
        )
    return rate


def fill_short_gaps(values: np.ndarray, t: np.ndarray, max_gap_s: float, dt_s: float, channel: str, file: str) -> np.ndarray:
    """Linearly interpolate runs of NaN no longer than ``max_gap_s``; a longer run is an error.

    A gap's duration is its number of missing samples times the median sampling period
    ``dt_s``. Gaps at the start or end take the nearest valid value.
    """
    missing = np.isnan(values)
    if not missing.any():
        return values
    if missing.all():
        raise PipelineError("channel has no values (all missing)", file=file, column=channel,
                            hint="check the column mapping in ingest.columns")
    edges = np.diff(np.concatenate([[0], missing.view(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # exclusive
    duration = (ends - starts) * dt_s
    too_long = np.flatnonzero(duration > max_gap_s + 1e-9)
    if too_long.size:
        k = too_long[0]
        raise PipelineError(
            f"{ends[k] - starts[k]} missing samples ({duration[k]:.3g} s) at rows {starts[k] + 1}-{ends[k]}"
            f" ({too_long.size} gap(s) longer than ingest.max_gap_s = {max_gap_s:g} s)",
            file=file, row=f"{starts[k] + 1}-{ends[k]}", column=channel,
            hint="exclude the run, cut it before the gap, or raise ingest.max_gap_s if interpolating it is acceptable",
        )
    filled = values.copy()
    filled[missing] = np.interp(t[missing], t[~missing], values[~missing])
    return filled


def check_angle_units(steer_rad: np.ndarray | None, psi_rad: np.ndarray | None, t_s: np.ndarray,
                      max_steer_rad: float, max_yaw_rate_rad_s: float, file: str,
                      declared: dict[str, str]) -> None:
    """Angles declared in radians that can only be degrees.

    Rule: the steering-wheel angle is in degrees if its 99th percentile of |steer| exceeds
    ``max_steer_rad`` (default pi: half a turn, far beyond lane keeping at speed); the heading
    is in degrees if its 99th percentile of |d psi/dt| (after unwrapping) exceeds
    ``max_yaw_rate_rad_s`` (default 1.5 rad/s: at 80 km/h that is 33 m/s^2 of lateral
    acceleration, beyond any tyre). A percentile, so that a few glitches do not decide.
    Only channels declared in rad are checked.
    """
    if steer_rad is not None and declared.get("steer") == "rad":
        p99 = float(np.percentile(np.abs(steer_rad), 99))
        if p99 > max_steer_rad:
            raise PipelineError(
                f"steering-wheel angle declared in rad, but 99% of |steer| reach {p99:.3g} rad "
                f"(> ingest.max_steer_rad = {max_steer_rad:g}); it looks like degrees",
                file=file, column="steer", hint="declare the unit: ingest.columns: {steer: {column: ..., unit: deg}}",
            )
    if psi_rad is not None and declared.get("psi") == "rad" and psi_rad.size > 1:
        rate = np.abs(np.diff(np.unwrap(psi_rad)) / np.diff(t_s))
        p99 = float(np.percentile(rate, 99))
        if p99 > max_yaw_rate_rad_s:
            raise PipelineError(
                f"heading declared in rad, but 99% of |d psi/dt| reach {p99:.3g} rad/s "
                f"(> ingest.max_yaw_rate_rad_s = {max_yaw_rate_rad_s:g}); it looks like degrees",
                file=file, column="psi", hint="declare the unit: ingest.columns: {psi: {column: ..., unit: deg}}",
            )


def check_finite(columns: dict[str, np.ndarray], file: str) -> None:
    """+inf / -inf in any channel is an error naming the channel and first row (NaN = missing)."""
    for ch, v in columns.items():
        bad = np.flatnonzero(np.isinf(v))
        if bad.size:
            raise PipelineError(
                f"non-finite value {v[bad[0]]} ({bad.size} such cell(s))", file=file, row=int(bad[0]) + 1, column=ch,
                hint="an infinite value is a sensor or export fault: fix or blank the cell (a blank short gap is interpolated)",
            )


def check_lateral(lateral_m: np.ndarray, max_abs_m: float, file: str, derived: bool) -> None:
    """|lateral| beyond ``max_abs_m`` (default 10 m, far off any lane) is an error."""
    over = np.flatnonzero(np.abs(lateral_m) > max_abs_m)
    if over.size:
        i = int(over[0])
        how = "derived from x, y and the road" if derived else "logged"
        raise PipelineError(
            f"|lateral| = {abs(lateral_m[i]):.4g} m ({how}) exceeds ingest.max_abs_lateral_m = {max_abs_m:g} m "
            f"({over.size} sample(s), max {np.abs(lateral_m).max():.4g} m)",
            file=file, row=i + 1, column="lateral",
            hint="a wrong unit (e.g. cm declared as m), a wrong frame (ingest.frame: origin_m, rotation_deg, mirror_y) "
                 "or the wrong road (road.centreline_file); raise ingest.max_abs_lateral_m only if the car really left the road",
        )


def check_curves_covered(station_m: np.ndarray, road, file: str) -> None:
    """The log must drive through every curve of the road (training runs too): a short log
    would otherwise silently lose curves in segmentation."""
    curves = road.curves
    if not len(curves):
        return
    lo, hi = float(np.nanmin(station_m)), float(np.nanmax(station_m))
    covered = (curves["station_start"].to_numpy() >= lo) & (curves["station_end"].to_numpy() <= hi)
    if not covered.all():
        n = int(covered.sum())
        missing = curves["curve"].to_numpy()[~covered]
        raise PipelineError(
            f"the log covers {n} of the road's {len(curves)} curves (station {lo:.1f} to {hi:.1f} m; "
            f"curve(s) {', '.join(map(str, missing[:6]))}{' ...' if missing.size > 6 else ''} not driven through)",
            file=file, column="station",
            hint="exclude the run (an aborted drive), or describe the road the log was driven on (road section)",
        )
