"""How optimal a reference trajectory is: its minimum time to line crossing and maximum lateral acceleration.

H.III of the thesis calls an HCR more optimal when a car following it exactly at the road
speed V has a higher minimum time to line crossing (TLC) and a lower maximum lateral
acceleration. Both are computed from the reference path over the windows its profiles cover
(prepositioning and curve phase of every curve), per curve direction:

* TLC: :func:`pipeline.metrics.driving.time_to_line_crossing` (the metrics' definition) of the
  reference's lateral offset l, its heading relative to the road psi_e = atan2(l', 1 - kappa l)
  (l' = dl/ds, kappa the road curvature; the angle of the path's tangent to the road, as
  :func:`pipeline.hcr.profiles.road_reference` computes it) and psi_e's rate V dpsi_e/ds.
* lateral acceleration: V^2 |kappa_P| with kappa_P the path curvature of the reference file.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

def optimality_columns(reference: str) -> list[str]:
    """Columns of ``hcr_optimality.csv``: the reference factor's level (a column named by the
    factor, ``hcr`` in the demo), the driver of a personalised one, ``reference_file`` (the
    reference file's stem; not ``reference``, which a lab may name a factor), the direction and
    the two criteria."""
    return [reference, "participant", "reference_file", "direction", "min_tlc_s", "max_lat_acc_mps2"]


def path_tlc_and_lateral_acceleration(station_m: np.ndarray, lateral_m: np.ndarray, road_curvature: np.ndarray,
                                      path_curvature: np.ndarray, speed_mps: float, lane_width_m: float = 3.6,
                                      car_width_m: float = 1.8, cap_s: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """TLC [s] and lateral acceleration [m/s^2] of a car following a path exactly at ``speed_mps``.

    psi_e = atan2(dl/ds, 1 - kappa l), psi_e' = V dpsi_e/ds (derivatives by second-order differences
    on the station grid), TLC = :func:`~pipeline.metrics.driving.time_to_line_crossing`
    (l, psi_e, psi_e', V), lateral acceleration = V^2 kappa_P.

    Example: on a straight road, a path leaving the centreline tangentially on an arc of radius
    R has at its start TLC = sqrt(2 d R) / V (d = (lane - car) / 2, the parabola l = V^2 t^2 /
    (2 R)) and lateral acceleration V^2 / R: R = 500 m, V = 22.22 m/s give 1.350 s and 0.988 m/s^2.
    """
    from pipeline.metrics.driving import time_to_line_crossing

    station_m = np.asarray(station_m, dtype=float)
    lateral_m = np.asarray(lateral_m, dtype=float)
    slope = np.gradient(lateral_m, station_m, edge_order=2)
    heading_error = np.arctan2(slope, 1.0 - np.asarray(road_curvature, dtype=float) * lateral_m)
    heading_rate = speed_mps * np.gradient(heading_error, station_m, edge_order=2)
    tlc = time_to_line_crossing(lateral_m, heading_error, heading_rate, np.full_like(lateral_m, speed_mps),
                                lane_width_m, car_width_m, cap_s)
    return tlc, speed_mps**2 * np.asarray(path_curvature, dtype=float)


def direction_windows(road: Any, station_m: np.ndarray, extents: dict[str, tuple[float, float]]) -> dict[str, np.ndarray]:
    """Per direction, the stations inside a window [start + a, start + b] of a curve of that direction.

    ``extents`` maps a direction to the (a, b) station range of its profile relative to the
    curve start.
    """
    station_m = np.asarray(station_m, dtype=float)
    masks = {d: np.zeros(station_m.size, dtype=bool) for d in extents}
    for row in road.curves.itertuples():  # one iteration per curve
        if row.direction in extents:
            a, b = extents[row.direction]
            masks[row.direction] |= (station_m >= row.station_start + a) & (station_m <= row.station_start + b)
    return masks


def reference_optimality(reference: pd.DataFrame, road: Any, extents: dict[str, tuple[float, float]], speed_mps: float,
                         lane_width_m: float, car_width_m: float, cap_s: float = 20.0) -> dict[str, tuple[float, float]]:
    """Per direction: (minimum TLC [s], maximum |lateral acceleration| [m/s^2]) of one reference file
    (``station, lateral, path_curvature``) over the windows of that direction's curves."""
    station = reference["station"].to_numpy(float)
    tlc, acc = path_tlc_and_lateral_acceleration(station, reference["lateral"].to_numpy(float), road.curvature(station),
                                                 reference["path_curvature"].to_numpy(float), speed_mps, lane_width_m,
                                                 car_width_m, cap_s)
    out = {}
    for direction, mask in direction_windows(road, station, extents).items():
        out[direction] = (float(tlc[mask].min()), float(np.abs(acc[mask]).max())) if mask.any() else (np.nan, np.nan)
    return out
