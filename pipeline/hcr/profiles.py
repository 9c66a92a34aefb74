"""Reference trajectories (HCR) from day-1 driving, METHOD.md section 5.

1. **Curve profiles**: per curve, the lateral offset [m] against station relative to curve
   start, over the prepositioning + curve window ``-prepositioning_s V .. curve_s V``,
   linearly interpolated on the grid ``k * grid_step_m`` (curve start is a grid point).
2. **Direction profiles**: the mean over curves (class average: all day-1 measured curves of
   that direction of all drivers whose dominant class for it matches; personalised: the
   driver's own day-1 measured curves of that direction; centreline: zero, or the driver
   model's path with ``hcr.centreline: driver_model``). Unclassified
   curves (class 0) and curves whose window is not fully covered by finite samples are left
   out and counted.
3. **Road reference**: the left profile on every left curve, the right one on every right
   curve, zero on the straights. Outside each window the profile's edge value and edge slope
   (a tangent line) are faded to zero by a raised cosine ``w(x) = (1 + cos(pi x / T)) / 2``
   over ``T = taper_m``: value and slope are continuous at the window edge (w(0) = 1,
   w'(0) = 0) and reach zero with zero slope at ``x = T`` (w(T) = w'(T) = 0). The measured
   profile inside the window is unchanged.
4. **Path quantities** of the offset path ``P(s) = C(s) + l(s) n(s)`` (C the centreline, n its
   left normal, kappa its curvature, l the lateral offset; ' = d/ds along the centreline):

   * ``x, y`` = :meth:`Road.to_world`
   * ``psi = psi_road + atan2(l', 1 - kappa l)`` (exact tangent of the offset path; it is the
     ``psi_road + atan(l')`` of METHOD.md when ``kappa l << 1``); with
     ``reference_heading: yaw`` (default) the steady-state side-slip beta_ss(kappa_P) of the
     bicycle model is subtracted (the yaw angle of a car that holds the path)
   * path curvature ``kappa_P = [(1 - kappa l)(kappa (1 - kappa l) + l'') + l' (kappa' l + 2 kappa l')]
     / ((1 - kappa l)^2 + l'^2)^(3/2)`` (curvature of a parametric curve from P' and P''
     in the Frenet frame; kappa_P = kappa when l = 0, kappa / (1 - kappa c) for a constant
     offset c on an arc)
   * ``steer = delta_R``, with steering ratio ``steering_ratio`` and the road's speed:
     ``steer_model: dynamic`` (default) the angle whose response of the bicycle model has the
     path curvature ``kappa_P`` along the road driven at that speed, the inverse dynamics
     applied non-causally behind a zero-phase low-pass of ``steer_lowpass_hz``
     (:func:`pipeline.sim.vehicle.dynamic_steering_wheel_angle`; equal to the steady-state
     angle on arcs, leading it in the clothoids); ``steer_model: steady_state`` (METHOD.md's
     words) the steady-state steering-wheel angle of the bicycle model for ``kappa_P``
     (:func:`pipeline.sim.steady_state_steering_wheel_angle`).

   l' and l'' come from a cubic Savitzky-Golay filter over ``derivative_window_m`` (exact for
   polynomials up to degree 3; averaged driver profiles still carry millimetre noise, which
   plain second differences on a 0.5 m grid would turn into curvature noise larger than the
   road's own curvature).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError

REFERENCE_COLUMNS = ["station", "lateral", "x", "y", "psi", "steer", "path_curvature"]
DIRECTIONS = ("left", "right")


@dataclass
class CurveProfiles:
    """Lateral profiles of many curves on one relative-station grid.

    ``curves`` has one row per profile (``participant, day, haptic, trial, training, run_id, curve,
    direction, class``...); ``lateral_m[i]`` is the profile of row i on ``station_rel_m``
    (NaN where the window is not covered).
    """

    curves: pd.DataFrame
    station_rel_m: np.ndarray
    lateral_m: np.ndarray


@dataclass
class Profile:
    """One direction's HCR profile against station relative to curve start."""

    station_rel_m: np.ndarray
    lateral_m: np.ndarray
    n_curves: int = 0
    n_drivers: int = 0


def profile_grid(grid_step_m: float, speed_mps: float, prepositioning_s: float, curve_s: float) -> np.ndarray:
    """Relative stations ``k * grid_step_m`` inside ``[-prepositioning_s V, curve_s V]`` [m]."""
    lo, hi = -prepositioning_s * speed_mps, curve_s * speed_mps
    k = np.arange(int(np.ceil(lo / grid_step_m - 1e-9)), int(np.floor(hi / grid_step_m + 1e-9)) + 1)
    return k * grid_step_m


def curve_profiles(df: pd.DataFrame, segments: pd.DataFrame, station_rel_m: np.ndarray) -> np.ndarray:
    """Lateral profile of every segment row on the relative grid, shape (n_curves, n_grid).

    The profile of a curve is ``lateral`` linearly interpolated at ``station_start +
    station_rel_m``; grid points outside the logged station range, or next to a NaN sample,
    are NaN. ``df`` (a DataFrame or mapping of arrays) needs ``station`` (increasing) and
    ``lateral``; ``segments`` ``station_start``.
    """
    station = np.asarray(df["station"], dtype=float)
    lateral = np.asarray(df["lateral"], dtype=float)
    grid = np.asarray(station_rel_m, dtype=float)
    starts = np.asarray(segments["station_start"], dtype=float)
    out = np.full((starts.size, grid.size), np.nan)
    if station.size < 2:
        return out
    running_max = np.maximum.accumulate(station)
    for j, s0 in enumerate(starts):  # one per curve
        target = s0 + grid
        i0 = max(int(np.searchsorted(running_max, target[0], side="left")) - 1, 0)
        i1 = min(int(np.searchsorted(running_max, target[-1], side="right")) + 1, station.size)
        s, lat = station[i0:i1], lateral[i0:i1]
        if s.size < 2 or np.any(np.diff(s) <= 0):
            continue  # not covered, or the car went backwards: no usable profile
        prof = np.interp(target, s, lat)
        prof[(target < s[0]) | (target > s[-1])] = np.nan
        out[j] = prof
    return out


def eligible(profiles: CurveProfiles) -> np.ndarray:
    """Curves that may enter an HCR: manual session, not training, classified, fully covered window."""
    c = profiles.curves
    train = c["training"].astype(str).str.lower().isin(["true", "1"]).to_numpy()
    # ``haptic``: the run has a level of a within factor (RunMeta.haptic); without the column
    # (e.g. the synthetic generator's day-1 curves) every curve is of the manual session
    manual = ~c["haptic"].astype(bool).to_numpy() if "haptic" in c else np.ones(len(c), bool)
    return (manual & ~train & (c["class"].astype(int) != 0).to_numpy()
            & np.isfinite(profiles.lateral_m).all(axis=1))


def _curve_arrays(profiles: CurveProfiles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # eligibility, direction and participant of every curve, once per set of profiles: an
    # HCR per participant would otherwise recompute them (pandas text columns) each time
    cached = profiles.__dict__.get("_curve_arrays")
    if cached is None:
        c = profiles.curves
        cached = (eligible(profiles), c["direction"].astype(str).to_numpy(), c["participant"].astype(str).to_numpy())
        profiles.__dict__["_curve_arrays"] = cached
    return cached


def _mean_profile(profiles: CurveProfiles, mask: np.ndarray, what: str) -> Profile:
    if not mask.any():
        raise PipelineError(f"no usable day-1 curves for {what}",
                            hint="check curves.csv (classes) and that the runs' windows are complete")
    participants = _curve_arrays(profiles)[2][mask]
    return Profile(profiles.station_rel_m.copy(), profiles.lateral_m[mask].mean(axis=0),
                   int(mask.sum()), int(np.unique(participants).size))


def class_average_profile(profiles: CurveProfiles, driver_classes: pd.DataFrame, direction: str, dominant_class: int) -> Profile:
    """Mean profile over all eligible curves of ``direction`` of all drivers whose dominant
    class for that direction is ``dominant_class``.

    Every curve weighs the same (a driver with more usable curves weighs more), as METHOD.md
    section 5 defines the class average over curves.
    """
    dc = driver_classes
    drivers = set(dc.loc[(dc["direction"] == direction) & (dc["dominant_class"].astype(int) == int(dominant_class)),
                         "participant"].astype(str))
    usable, directions, participants = _curve_arrays(profiles)
    mask = usable & (directions == direction) & np.isin(participants, list(drivers))
    return _mean_profile(profiles, mask, f"class {dominant_class} in {direction} curves")


def personalised_profile(profiles: CurveProfiles, participant: str, direction: str) -> Profile:
    """Mean profile over the participant's own eligible day-1 curves of ``direction``."""
    usable, directions, participants = _curve_arrays(profiles)
    mask = usable & (directions == direction) & (participants == str(participant))
    return _mean_profile(profiles, mask, f"participant {participant}, {direction} curves")


def centreline_profile(station_rel_m: np.ndarray) -> Profile:
    """Zero offset on the grid."""
    grid = np.asarray(station_rel_m, dtype=float)
    return Profile(grid.copy(), np.zeros_like(grid))


CENTRELINES = ("zero", "driver_model")


def driver_model_centreline_profile(station_rel_m: np.ndarray, direction: str, road: Any, sim_cfg: Any,
                                    tuning: str = "centreline") -> Profile:
    """The centreline HCR as the thesis generated it: the path of the Saleh driver model
    (``sim.driver.tunings[tuning]``, by default ``centreline``) driving one curve alone.

    The curve has the geometry of the first ``direction`` curve of ``road`` (radius, clothoid
    and total length); the model drives it at ``sim_cfg.vehicle.V`` from rest on the
    centreline of a straight that covers the profile's prepositioning window, with the sim
    section's wheel, time step and discretisation (:func:`pipeline.sim.scenario.simulate_from_config`,
    no controller, no noise). Its lateral offset against station relative to curve start,
    linearly interpolated on ``station_rel_m``, is the profile (``hcr.centreline: driver_model``).
    The model has no preview, so the profile is 0 up to curve start.
    """
    from pipeline.road.geometry import Road
    from pipeline.sim.scenario import simulate_from_config

    grid = np.asarray(station_rel_m, dtype=float)
    rows = road.curves[road.curves["direction"] == direction]
    if rows.empty:
        raise PipelineError(f"the road has no {direction} curve to drive the centreline driver model on",
                            hint="use hcr.centreline: zero, or a road with curves of both directions")
    c = rows.iloc[0]
    length = float(c.station_end - c.station_start)
    margin = 10.0
    # curve start on a sample (station V k dt), as in the simulation's own scenario
    step = sim_cfg.vehicle.V * sim_cfg.dt_s
    start = float(np.ceil((max(-grid[0], 0.0) + margin) / step)) * step
    one_curve = Road(pd.DataFrame([dict(curve=1, direction=direction, station_start=start, station_end=start + length,
                                        radius_m=float(c.radius_m), clothoid_m=float(c.clothoid_m))]),
                     length_m=start + max(grid[-1], length) + margin)
    run = simulate_from_config(sim_cfg, one_curve, tuning, None, None, one_curve.length_m / sim_cfg.vehicle.V)
    lateral = np.interp(start + grid, run["station"].to_numpy(), run["lateral"].to_numpy())
    return Profile(grid.copy(), lateral)


def centreline_profiles(station_rel_m: np.ndarray, centreline: str, road: Any = None, sim_cfg: Any = None) -> dict[str, Profile]:
    """The centreline HCR's left and right profiles: ``zero`` (exact zero offset) or
    ``driver_model`` (:func:`driver_model_centreline_profile`)."""
    if centreline == "zero":
        return {d: centreline_profile(station_rel_m) for d in DIRECTIONS}
    if centreline != "driver_model":
        raise PipelineError(f"unknown centreline HCR {centreline!r}", column="hcr.centreline", hint=f"use one of {', '.join(CENTRELINES)}")
    if road is None or sim_cfg is None:
        raise PipelineError("the driver-model centreline needs the road and the sim section", column="hcr.centreline")
    return {d: driver_model_centreline_profile(station_rel_m, d, road, sim_cfg) for d in DIRECTIONS}


def place_on_road(profile_left: Profile, profile_right: Profile, road: Any, station_m: np.ndarray, taper_m: float) -> np.ndarray:
    """Lateral offset along the road: each curve's profile, tapered to zero outside its window."""
    station_m = np.asarray(station_m, dtype=float)
    lateral = np.zeros_like(station_m)
    extents = []
    for row in road.curves.itertuples():  # one iteration per curve
        prof = profile_left if row.direction == "left" else profile_right
        rel, lat = np.asarray(prof.station_rel_m, dtype=float), np.asarray(prof.lateral_m, dtype=float)
        if rel.size < 2 or not np.isfinite(lat).all():
            raise PipelineError(f"the {row.direction} profile is empty or has NaN values (curve {row.curve})",
                                hint="build it from classified day-1 curves whose windows are fully covered by the log")
        a, b = rel[0], rel[-1]
        slope_a = (lat[1] - lat[0]) / (rel[1] - rel[0])
        slope_b = (lat[-1] - lat[-2]) / (rel[-1] - rel[-2])
        extents.append((row.station_start + a - taper_m, row.station_start + b + taper_m, row.curve))
        s = station_m - row.station_start
        inside = (s >= a) & (s <= b)
        lateral[inside] += np.interp(s[inside], rel, lat)
        before = (s < a) & (s > a - taper_m)
        x = a - s[before]
        lateral[before] += (lat[0] - slope_a * x) * 0.5 * (1 + np.cos(np.pi * x / taper_m))
        after = (s > b) & (s < b + taper_m)
        x = s[after] - b
        lateral[after] += (lat[-1] + slope_b * x) * 0.5 * (1 + np.cos(np.pi * x / taper_m))
    for (_, end, c1), (start, _, c2) in zip(extents[:-1], extents[1:]):
        if start < end:
            raise PipelineError(f"the HCR windows of curves {c1} and {c2} overlap by {end - start:.1f} m (with their tapers)",
                                hint="shorten hcr.taper_m or the segment windows (prepositioning_s, curve_s)")
    return lateral


def _derivatives(lateral: np.ndarray, step_m: float, window_m: float) -> tuple[np.ndarray, np.ndarray]:
    n_window = int(round(window_m / step_m)) // 2 * 2 + 1
    if window_m > 0 and n_window >= 5 and lateral.size >= n_window:
        from scipy.signal import savgol_filter

        d1 = savgol_filter(lateral, n_window, 3, deriv=1, delta=step_m, mode="interp")
        d2 = savgol_filter(lateral, n_window, 3, deriv=2, delta=step_m, mode="interp")
        return d1, d2
    d1 = np.gradient(lateral, step_m)
    return d1, np.gradient(d1, step_m)


def offset_path_curvature(kappa: np.ndarray, dkappa_ds: np.ndarray, lat: np.ndarray, dlat: np.ndarray, d2lat: np.ndarray) -> np.ndarray:
    """Curvature [1/m] of the path offset by ``lat`` from a centreline of curvature ``kappa``.

    kappa_P = [(1 - kappa l)(kappa (1 - kappa l) + l'') + l' (kappa' l + 2 kappa l')]
              / ((1 - kappa l)^2 + l'^2)^(3/2)

    Examples
    --------
    A constant offset of 1 m to the inside of a left arc of radius 100 m has radius 99 m:

    >>> float(offset_path_curvature(np.array([0.01]), np.zeros(1), np.ones(1), np.zeros(1), np.zeros(1))[0]) * 99
    1.0
    """
    a = 1 - kappa * lat
    num = a * (kappa * a + d2lat) + dlat * (dkappa_ds * lat + 2 * kappa * dlat)
    return num / (a**2 + dlat**2) ** 1.5


def road_reference(profile_left: Profile, profile_right: Profile, road: Any, cfg: Any, vehicle: Any = None,
                   speed_mps: float | None = None) -> pd.DataFrame:
    """The HCR along the whole road: :data:`REFERENCE_COLUMNS` on a ``grid_step_m`` grid.

    Parameters
    ----------
    profile_left, profile_right : direction profiles (:class:`Profile`).
    road : :class:`pipeline.road.geometry.Road`.
    cfg : the ``hcr`` section of params (grid_step_m, taper_m, derivative_window_m,
        steering_ratio, reference_heading, steer_model, steer_lowpass_hz; a ``cfg`` without
        ``steer_model`` uses steady_state).
    vehicle : :class:`pipeline.sim.config.VehicleConfig` for the steering angle and side-slip
        (default: its defaults); its R_s is replaced by ``cfg.steering_ratio`` and its V by
        ``speed_mps`` when given.

    Returns
    -------
    DataFrame ``station, lateral`` [m], ``x, y`` [m], ``psi`` [rad], ``steer`` [rad,
    steering wheel], ``path_curvature`` [1/m].
    """
    from pipeline.sim import VehicleConfig, steady_state_steering_wheel_angle
    from pipeline.sim.vehicle import dynamic_steering_wheel_angle, steady_state_sideslip

    steer_model = getattr(cfg, "steer_model", "steady_state")
    if steer_model not in ("steady_state", "dynamic"):
        raise PipelineError(f"unknown steer model {steer_model!r}", column="hcr.steer_model", hint="use steady_state or dynamic")
    vehicle = vehicle if vehicle is not None else VehicleConfig()
    update = {"R_s": cfg.steering_ratio}
    if speed_mps is not None:
        update["V"] = speed_mps
    vehicle = vehicle.model_copy(update=update)
    step = cfg.grid_step_m
    station = np.arange(0.0, road.length_m + step / 2, step)
    lateral = place_on_road(profile_left, profile_right, road, station, cfg.taper_m)
    dlat, d2lat = _derivatives(lateral, step, cfg.derivative_window_m)
    kappa = road.curvature(station)
    dkappa = np.gradient(kappa, step)
    x, y = road.to_world(station, lateral)
    psi = road.heading(station) + np.arctan2(dlat, 1 - kappa * lateral)
    path_kappa = offset_path_curvature(kappa, dkappa, lateral, dlat, d2lat)
    if steer_model == "dynamic":
        steer = dynamic_steering_wheel_angle(path_kappa, station, vehicle, cfg.steer_lowpass_hz)
    else:
        steer = steady_state_steering_wheel_angle(path_kappa, vehicle)
    if cfg.reference_heading == "yaw":
        psi = psi - steady_state_sideslip(path_kappa, vehicle)
    return pd.DataFrame({"station": station, "lateral": lateral, "x": x, "y": y, "psi": psi,
                         "steer": steer, "path_curvature": path_kappa})


def parse_pair(label: str) -> dict[str, int]:
    """``R3L5`` -> {'right': 3, 'left': 5}."""
    import re

    m = re.fullmatch(r"R([0-7])L([0-7])", str(label))
    if not m:
        raise PipelineError(f"{label!r} is not a class pair R<right>L<left>", hint="e.g. R3L5")
    return {"right": int(m.group(1)), "left": int(m.group(2))}
