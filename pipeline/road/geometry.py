"""Road geometry (METHOD.md section 3).

A road is a sequence of curves on a centreline that starts at station 0 heading along +x.
Each curve is an entry clothoid (curvature rising linearly from 0 to +-1/R), an arc of
constant curvature, and an exit clothoid; the curvature is therefore piecewise linear in
station and is evaluated exactly with :func:`numpy.interp`. Heading and position come from
integrating it on a grid that contains every breakpoint.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError

DIRECTION_SIGN = {"left": 1.0, "right": -1.0}
_GRID_STEP_M = 0.25


def _cumulative_trapezoid(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """scipy.integrate.cumulative_trapezoid(y, x, initial=0), without importing scipy.integrate
    (0.4 s at the start of every command that builds a road)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))])


@dataclass
class Road:
    """Curves of a road and its centreline.

    ``curves`` has one row per curve: ``curve`` (1-based), ``direction`` (``left``/``right``),
    ``station_start`` (start of the entry clothoid), ``station_end`` (end of the exit
    clothoid), ``radius_m``, ``clothoid_m``. ``length_m`` is the station of the road's end.
    """

    curves: pd.DataFrame
    length_m: float

    def __post_init__(self) -> None:
        c = self.curves
        knots_s = [0.0]
        knots_k = [0.0]
        for row in c.itertuples():
            k = DIRECTION_SIGN[row.direction] / row.radius_m
            a, b = row.station_start, row.station_end
            lc = min(row.clothoid_m, (b - a) / 2)
            knots_s += [a, a + lc, b - lc, b]
            knots_k += [0.0, k, k, 0.0]
        knots_s.append(max(self.length_m, knots_s[-1]))
        knots_k.append(0.0)
        self._knots_s = np.asarray(knots_s)
        self._knots_k = np.asarray(knots_k)
        grid = np.union1d(np.arange(0.0, self.length_m + _GRID_STEP_M, _GRID_STEP_M), self._knots_s)
        kappa = np.interp(grid, self._knots_s, self._knots_k)
        psi = _cumulative_trapezoid(kappa, grid)
        self._grid = grid
        self._psi = psi
        self._x = _cumulative_trapezoid(np.cos(psi), grid)
        self._y = _cumulative_trapezoid(np.sin(psi), grid)
        self._tree = None  # scipy.spatial.cKDTree, built on the first to_road

    # -- along the centreline -------------------------------------------------------------
    def curvature(self, station: np.ndarray | float) -> np.ndarray:
        """Centreline curvature [1/m] at ``station``, positive for a left curve."""
        return np.interp(station, self._knots_s, self._knots_k, left=0.0, right=0.0)

    def heading(self, station: np.ndarray | float) -> np.ndarray:
        """Centreline heading [rad] at ``station`` (0 along +x at the start)."""
        return np.interp(station, self._grid, self._psi)

    def centre_xy(self, station: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        return np.interp(station, self._grid, self._x), np.interp(station, self._grid, self._y)

    def to_world(self, station: np.ndarray, lateral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of a point ``lateral`` metres left of the centreline at ``station``."""
        cx, cy = self.centre_xy(station)
        psi = self.heading(station)
        return cx - np.sin(psi) * lateral, cy + np.cos(psi) * lateral

    def to_road(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Station and signed lateral offset (positive left) of world points.

        Nearest centreline grid point, then projection on its tangent; exact to well below a
        millimetre for offsets within the lane. Assumes the road does not pass near itself.
        """
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(np.column_stack([self._x, self._y]))
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        _, idx = self._tree.query(np.column_stack([x, y]))
        dx = x - self._x[idx]
        dy = y - self._y[idx]
        psi = self._psi[idx]
        along = dx * np.cos(psi) + dy * np.sin(psi)
        station = self._grid[idx] + along
        # second pass from the refined station removes the grid's discretisation error
        cx, cy = self.centre_xy(station)
        psi = self.heading(station)
        dx, dy = x - cx, y - cy
        station = station + dx * np.cos(psi) + dy * np.sin(psi)
        cx, cy = self.centre_xy(station)
        psi = self.heading(station)
        lateral = -(x - cx) * np.sin(psi) + (y - cy) * np.cos(psi)
        return station, lateral

    def curve_at(self, station: np.ndarray | float) -> np.ndarray:
        """1-based number of the curve whose [start, end] contains ``station``, 0 elsewhere."""
        s = np.atleast_1d(np.asarray(station, dtype=float))
        starts = self.curves["station_start"].to_numpy()
        ends = self.curves["station_end"].to_numpy()
        i = np.searchsorted(starts, s, side="right") - 1
        inside = (i >= 0) & (s <= ends[np.clip(i, 0, None)])
        return np.where(inside, i + 1, 0)


def default_road(
    directions: str = "LRRLRLLRLRRL",
    radius_m: float = 204.0,
    clothoid_m: float = 40.0,
    arc_m: float = 53.3,
    straight_m: float = 240.0,
) -> Road:
    """The thesis road: a straight before, between and after every curve (METHOD.md section 3)."""
    rows = []
    s = straight_m
    curve_len = 2 * clothoid_m + arc_m
    for i, d in enumerate(directions, start=1):
        rows.append(dict(curve=i, direction="left" if d == "L" else "right", station_start=s,
                         station_end=s + curve_len, radius_m=radius_m, clothoid_m=clothoid_m))
        s += curve_len + straight_m
    return Road(pd.DataFrame(rows), length_m=s)


def load_road(path: str | Path, clothoid_m: float = 40.0) -> Road:
    """A road file: CSV with ``start_station, end_station, direction, radius`` per curve.

    ``direction`` is ``left``/``right`` (or ``L``/``R``); an optional ``clothoid_m`` column
    overrides the clothoid length. The road ends one straight after the last curve.
    """
    path = Path(path)
    try:
        raw = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise PipelineError(f"cannot read road file: {err}", file=path) from None
    need = ["start_station", "end_station", "direction", "radius"]
    missing = [c for c in need if c not in raw.columns]
    if missing:
        raise PipelineError(f"missing column(s) {missing}", file=path, hint=f"a road file has columns {need}")
    dirs = raw["direction"].astype(str).str.strip().str.lower().replace({"l": "left", "r": "right"})
    bad = ~dirs.isin(["left", "right"])
    if bad.any():
        r = int(np.flatnonzero(bad)[0]) + 1
        raise PipelineError(f"direction {raw['direction'].iloc[r-1]!r} is not left/right", file=path, row=r, column="direction")
    for col in ["start_station", "end_station", "radius"]:
        vals = pd.to_numeric(raw[col], errors="coerce")
        if vals.isna().any():
            r = int(np.flatnonzero(vals.isna())[0]) + 1
            raise PipelineError("not a number", file=path, row=r, column=col)
        raw[col] = vals
    if (raw["end_station"] <= raw["start_station"]).any() or (raw["start_station"].diff().dropna() <= 0).any():
        raise PipelineError("curves must be in station order with end_station > start_station", file=path)
    curves = pd.DataFrame(dict(
        curve=np.arange(1, len(raw) + 1),
        direction=dirs,
        station_start=raw["start_station"].astype(float),
        station_end=raw["end_station"].astype(float),
        radius_m=raw["radius"].astype(float),
        clothoid_m=raw["clothoid_m"].astype(float) if "clothoid_m" in raw else clothoid_m,
    ))
    gaps = curves["station_start"].iloc[1:].to_numpy() - curves["station_end"].iloc[:-1].to_numpy()
    tail = float(np.median(gaps)) if len(gaps) else float(curves["station_start"].iloc[0])
    return Road(curves, length_m=float(curves["station_end"].iloc[-1] + tail))


def road_from_config(cfg) -> Road:
    """The road of the ``road`` section of params.yaml."""
    if cfg.road_file:
        return load_road(cfg.road_file, clothoid_m=cfg.clothoid_m)
    return default_road(cfg.directions, cfg.radius_m, cfg.clothoid_m, cfg.arc_m, cfg.straight_m)
