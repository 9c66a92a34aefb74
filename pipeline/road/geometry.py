"""Road geometry (METHOD.md section 3).

Two kinds of road:

* **Curves** (the default road, or ``road.road_file``): a sequence of curves on a centreline
  that starts at station 0 heading along +x. Each curve is an entry clothoid (curvature rising
  linearly from 0 to +-1/R), an arc of constant curvature, and an exit clothoid; the curvature
  is therefore piecewise linear in station and is evaluated exactly with :func:`numpy.interp`.
  Heading and position come from integrating it on a grid that contains every breakpoint.
* **A centreline polyline** (``road.centreline_file``: vertices ``x, y`` in driving order,
  :func:`load_centreline`). Station is the arc length along the polyline; station and lateral
  of a point are its exact orthogonal projection on the nearest segment; curvature is the
  turning of the segments per metre, smoothed (:func:`polyline_curvature`), and the curves
  are found in it as segment's ``curvature`` source finds them in a logged curvature.

Both files are read as the logs are (:func:`read_road_table`: delimiter, decimal comma, units
row and encoding detected by :func:`pipeline.ingest.readers.detect_text_layout`), parsed once
per process while unchanged (:func:`road_from_config`), and checked at a stage's entry
(:func:`check_road_files`) so that a bad value is one error before any run is read.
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
    #: (n, 2) vertices of a polyline road (then ``curvature_profile`` is its station -> curvature); None = curves
    centreline_xy: np.ndarray | None = None
    curvature_profile: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        self._tree = None  # scipy.spatial.cKDTree, built on the first to_road
        if self.centreline_xy is not None:
            self._init_polyline()
            return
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

    def _init_polyline(self) -> None:
        xy = np.asarray(self.centreline_xy, dtype=float)
        seg = np.diff(xy, axis=0)
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self._seg_dir = seg / self._seg_len[:, None]
        seg_psi = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
        # station = arc length of the smooth curve through the vertices: a chord under a turn of
        # theta (the mean turn at its two vertices) is 1 + theta^2/24 shorter than its arc (circle)
        turn = np.concatenate([[0.0], np.diff(seg_psi), [0.0]])
        theta = 0.5 * (np.abs(turn[:-1]) + np.abs(turn[1:]))
        self._seg_scale = 1.0 + theta ** 2 / 24.0
        self._grid = np.concatenate([[0.0], np.cumsum(self._seg_len * self._seg_scale)])
        self._x, self._y = xy[:, 0], xy[:, 1]
        self._seg_psi = seg_psi
        self._psi = np.append(seg_psi, seg_psi[-1])  # heading of the segment that starts at each vertex
        self._knots_s, self._knots_k = (np.asarray(a, dtype=float) for a in self.curvature_profile)

    @property
    def is_polyline(self) -> bool:
        return self.centreline_xy is not None

    # -- along the centreline -------------------------------------------------------------
    def curvature(self, station: np.ndarray | float) -> np.ndarray:
        """Centreline curvature [1/m] at ``station``, positive for a left curve."""
        return np.interp(station, self._knots_s, self._knots_k, left=0.0, right=0.0)

    def heading(self, station: np.ndarray | float) -> np.ndarray:
        """Centreline heading [rad] at ``station`` (0 along +x at the start; a polyline's own heading).

        On a polyline it is the heading of the segment containing ``station`` (so that
        :meth:`to_world` inverts :meth:`to_road` exactly)."""
        if self.is_polyline:
            return self._seg_psi[self._segment_of(station)]
        return np.interp(station, self._grid, self._psi)

    def _segment_of(self, station: np.ndarray | float) -> np.ndarray:
        i = np.searchsorted(self._grid, station, side="right") - 1
        return np.clip(i, 0, self._seg_len.size - 1)

    def centre_xy(self, station: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        if self.is_polyline:  # on the segment's line, also beyond the ends
            i = self._segment_of(station)
            along = (np.asarray(station, dtype=float) - self._grid[i]) / self._seg_scale[i]
            return self._x[i] + along * self._seg_dir[i, 0], self._y[i] + along * self._seg_dir[i, 1]
        return np.interp(station, self._grid, self._x), np.interp(station, self._grid, self._y)

    def to_world(self, station: np.ndarray, lateral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of a point ``lateral`` metres left of the centreline at ``station``."""
        cx, cy = self.centre_xy(station)
        psi = self.heading(station)
        return cx - np.sin(psi) * lateral, cy + np.cos(psi) * lateral

    def to_road(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Station and signed lateral offset (positive left) of world points.

        Curves road: nearest centreline grid point, then projection on its tangent; exact to
        well below a millimetre for offsets within the lane. Polyline road: exact orthogonal
        projection on the nearest of the segments (station = the vertex's station + the
        distance along the segment times its arc / chord ratio) next to the 4 nearest vertices (so not the
        nearest vertex; the first and last segments extend beyond the ends). Assumes the road
        does not pass near itself.
        """
        if self.is_polyline:
            return self._project_on_polyline(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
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

    def _project_on_polyline(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        from scipy.spatial import cKDTree

        if self._tree is None:
            self._tree = cKDTree(np.column_stack([self._x, self._y]))
        n_seg = self._seg_len.size
        k = min(4, self._x.size)
        _, near = self._tree.query(np.column_stack([x, y]), k=k)
        near = near.reshape(x.size, k)
        # candidate segments: the one ending and the one starting at each near vertex
        cand = np.clip(np.concatenate([near - 1, near], axis=1), 0, n_seg - 1)
        px = x[:, None] - self._x[cand]
        py = y[:, None] - self._y[cand]
        ux, uy = self._seg_dir[cand, 0], self._seg_dir[cand, 1]
        along = px * ux + py * uy
        lo = np.where(cand == 0, -np.inf, 0.0)  # the end segments extend beyond the polyline
        hi = np.where(cand == n_seg - 1, np.inf, self._seg_len[cand])
        along = np.clip(along, lo, hi)
        ex, ey = px - along * ux, py - along * uy
        best = np.argmin(ex * ex + ey * ey, axis=1)
        rows = np.arange(x.size)
        i, a = cand[rows, best], along[rows, best]
        station = self._grid[i] + a * self._seg_scale[i]
        side = np.sign(ux[rows, best] * py[rows, best] - uy[rows, best] * px[rows, best])  # cross(u, p) > 0: left
        lateral = side * np.hypot(ex[rows, best], ey[rows, best])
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
    """A road file: a text table with ``start_station, end_station, direction, radius`` per curve.

    The file may be written like the lab's logs (read by :func:`read_road_table`: any of the
    logs' delimiters, a decimal comma, a units row, cp1252). ``direction`` is ``left``/``right``
    (or ``L``/``R``); an optional ``clothoid_m`` column overrides the clothoid length. The road
    ends one straight after the last curve.

    Parameters
    ----------
    path : str or Path
        The road file (``road.road_file``).
    clothoid_m : float
        Clothoid length of a curve without its own ``clothoid_m``.

    Returns
    -------
    Road

    Raises
    ------
    PipelineError
        Unreadable file, a missing column, a cell that is not a number or direction (naming
        the row, the column and the text), or curves out of station order.
    """
    path = Path(path)
    need = ["start_station", "end_station", "direction", "radius"]
    table = read_road_table(path, "road file", need, hint=f"a road file has columns {need}")
    dirs = pd.Series(table.cells["direction"]).str.lower().replace({"l": "left", "r": "right"})
    bad = ~dirs.isin(["left", "right"])
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise PipelineError(f"direction {table.cells['direction'][k]!r} is not left/right", file=path, row=k + 1,
                            column="direction", hint=table.where(k))
    raw = {col: table.numbers(col) for col in ["start_station", "end_station", "radius"]
           + (["clothoid_m"] if "clothoid_m" in table.cells else [])}
    start, end = raw["start_station"], raw["end_station"]
    if (end <= start).any() or (np.diff(start) <= 0).any():
        raise PipelineError("curves must be in station order with end_station > start_station", file=path)
    curves = pd.DataFrame(dict(
        curve=np.arange(1, start.size + 1),
        direction=dirs.to_numpy(dtype=object),
        station_start=start,
        station_end=end,
        radius_m=raw["radius"],
        clothoid_m=raw["clothoid_m"] if "clothoid_m" in raw else clothoid_m,
    ))
    gaps = curves["station_start"].iloc[1:].to_numpy() - curves["station_end"].iloc[:-1].to_numpy()
    tail = float(np.median(gaps)) if len(gaps) else float(curves["station_start"].iloc[0])
    return Road(curves, length_m=float(curves["station_end"].iloc[-1] + tail))


def polyline_curvature(xy: np.ndarray, smoothing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Curvature [1/m] of a polyline against station, positive to the left.

    Raw curvature at interior vertex i: the turn of the heading between its two segments
    divided by the mean of their lengths, ``(psi_i - psi_{i-1}) / ((l_{i-1} + l_i) / 2)``
    (exact for vertices on a circle). It is resampled on a uniform station grid (the median
    segment length) and smoothed by a Savitzky-Golay filter of order 2 over ``smoothing_m``
    metres (0 = none), which leaves a clothoid's linear curvature and an arc's constant one
    unchanged and rounds each corner of the profile over half the window.

    Example: the vertices of a circle of radius 200 m give 0.005 everywhere.
    """
    xy = np.asarray(xy, dtype=float)
    seg = np.diff(xy, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    station = np.concatenate([[0.0], np.cumsum(length)])
    psi = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    kappa = np.zeros(station.size)
    kappa[1:-1] = np.diff(psi) / (0.5 * (length[:-1] + length[1:]))
    kappa[0], kappa[-1] = kappa[1], kappa[-2]
    step = float(np.median(length))
    grid = np.arange(0.0, station[-1] + 0.5 * step, step)
    grid[-1] = min(grid[-1], station[-1])
    k_grid = np.interp(grid, station, kappa)
    window = int(round(smoothing_m / step)) | 1  # odd number of samples
    if smoothing_m > 0 and window >= 5 and window < grid.size:
        from scipy.signal import savgol_filter

        k_grid = savgol_filter(k_grid, window, 2, mode="interp")
    return grid, k_grid


def road_from_centreline(xy: np.ndarray, smoothing_m: float = 5.0, curvature_threshold: float = 1e-4,
                         min_curve_length_m: float = 50.0, file: str | Path | None = None) -> Road:
    """A road from its centreline vertices (in the pipeline's frame, driving order).

    Curves are the stretches of the smoothed curvature (:func:`polyline_curvature`) found as
    segment's ``curvature`` source finds them (``|curvature| > curvature_threshold`` of one
    sign for at least ``min_curve_length_m``; start and end where a line fitted to the
    clothoid edge reaches zero); ``radius_m`` is 1 / the curve's peak |curvature|,
    ``clothoid_m`` the distance from its start to where |curvature| first reaches 95 % of it.
    """
    from types import SimpleNamespace

    from pipeline.road.curves import curves_from_curvature

    station, kappa = polyline_curvature(xy, smoothing_m)
    rule = SimpleNamespace(curvature_threshold=curvature_threshold, min_curve_length_m=min_curve_length_m,
                           onset="extrapolate", onset_fit_fraction=0.9)
    s_start, s_end, sign = curves_from_curvature(station, kappa, rule)
    if s_start.size == 0:
        raise PipelineError(f"no curve found in the centreline (|curvature| never above {curvature_threshold:g} 1/m "
                            f"for {min_curve_length_m:g} m)", file=file,
                            hint="check the file is the road's centreline in metres, or lower road.centreline_curvature_threshold")
    peak = np.empty(s_start.size)
    clothoid = np.empty(s_start.size)
    for j, (a, b) in enumerate(zip(s_start, s_end)):  # one iteration per curve
        inside = (station >= a) & (station <= b)
        k = np.abs(kappa[inside])
        peak[j] = k.max()
        clothoid[j] = station[inside][np.argmax(k >= 0.95 * peak[j])] - a
    curves = pd.DataFrame(dict(
        curve=np.arange(1, s_start.size + 1), direction=np.where(sign > 0, "left", "right"),
        station_start=s_start, station_end=s_end, radius_m=1.0 / peak, clothoid_m=clothoid,
    ))
    return Road(curves, length_m=float(station[-1]), centreline_xy=np.asarray(xy, dtype=float),
                curvature_profile=(station, kappa))


def load_centreline(path: str | Path, frame=None) -> np.ndarray:
    """Vertices of a centreline file, in the pipeline's frame.

    The file has columns ``x, y`` in metres in driving order and may be written like the
    lab's logs (:func:`read_road_table`: ``;``, a decimal comma, a units row, cp1252, CRLF).

    Parameters
    ----------
    path : str or Path
        The centreline file (``road.centreline_file``).
    frame : FrameConfig, optional
        The ``ingest.frame`` section (:mod:`pipeline.road.frame`): the vertices are in the
        logs' coordinates and are transformed like them.

    Returns
    -------
    numpy.ndarray
        (n, 2) vertices.

    Raises
    ------
    PipelineError
        Unreadable file, no ``x``/``y`` column, a vertex that is not a number (naming the row,
        the column and the text), or fewer than 3 distinct consecutive vertices.
    """
    from pipeline.road.frame import is_identity, to_pipeline_frame

    path = Path(path)
    table = read_road_table(path, "centreline file", ["x", "y"],
                            hint="a centreline file has columns x, y (metres, in the logs' coordinates, driving order)")
    xy = np.column_stack([table.numbers("x"), table.numbers("y")])
    step = np.hypot(*np.diff(xy, axis=0).T)
    if xy.shape[0] < 3 or (step == 0).any():
        r = int(np.flatnonzero(step == 0)[0]) + 2 if (step == 0).any() else None
        raise PipelineError("a centreline needs at least 3 distinct consecutive vertices" + (" (repeated vertex)" if r else ""),
                            file=path, row=r, hint="remove repeated vertices" + (f" ({table.where(r - 1)})" if r else ""))
    if not is_identity(frame):
        x, y, _ = to_pipeline_frame(xy[:, 0], xy[:, 1], None, tuple(frame.origin_m), frame.rotation_deg, frame.mirror_y)
        xy = np.column_stack([x, y])
    return xy


# -- reading the road's files ---------------------------------------------------------------

@dataclass
class RoadTable:
    """The cells of a road text file (:func:`read_road_table`), as text, with where each row is.

    ``cells`` maps each column of the header to its stripped text per data row; ``lines`` is
    the 1-based line of the file of each data row (blank lines are skipped, so the two differ).
    """

    path: Path
    what: str  # "centreline file", "road file": the noun of error messages
    layout: object  # pipeline.ingest.readers.TextLayout
    cells: dict[str, list[str]]
    lines: np.ndarray

    def where(self, k: int) -> str:
        """Hint for data row index ``k`` (0-based): its line and how the file was read."""
        return f"line {int(self.lines[k])} of the file, read as {self.layout.describe()}"

    def numbers(self, column: str) -> np.ndarray:
        """The column as finite floats; the first cell that is not one is an error showing its text.

        Python's float (via numpy) parses, which rounds correctly, so a plain CSV gives the
        values the previous pandas reader gave.
        """
        decimal_comma = self.layout.decimal == ","
        texts = self.cells[column]
        clean = [t.replace(",", ".") for t in texts] if decimal_comma else texts
        try:
            values = np.asarray(clean, dtype=float)
        except ValueError:  # find the first bad cell only when there is one (the fast path is C)
            values = np.array([_to_float(t) for t in clean])
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            text = texts[k]
            message = "empty cell, not a number" if text == "" else f"{text!r} is not a number"
            if not decimal_comma and "," in text and self.layout.delimiter != ",":
                message += " (the file's decimal point is '.': its first rows have no decimal comma)"
            raise PipelineError(message, file=self.path, row=k + 1, column=column,
                                hint=f"{self.where(k)}; every value of {column!r} must be a finite number")
        return values


def _to_float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


def read_road_table(path: str | Path, what: str, required: list[str], hint: str) -> RoadTable:
    """Read a road text file with the logs' text-format detection.

    The delimiter, the decimal comma, a units row under the header and the encoding (UTF-8,
    else cp1252, else latin-1) are found as the logs' reader finds them
    (:func:`pipeline.ingest.readers.detect_text_layout`), so a lab writes its road's files
    like its logs. Cells are kept as text so that an error can show the offending value.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        Its noun in messages (``"centreline file"``).
    required : list of str
        Columns it must have.
    hint : str
        What the file should look like (the hint of a missing column or an unreadable file).

    Returns
    -------
    RoadTable

    Raises
    ------
    PipelineError
        The file cannot be read, has no header or delimiter, lacks a required column, or a
        row has a different number of fields than the header.
    """
    from pipeline.ingest.columns import check_duplicated
    from pipeline.ingest.readers import TextFormat, detect_text_layout, text_encoding

    path = Path(path)
    try:
        data = path.read_bytes()
        if not data.strip():
            raise PipelineError(f"empty {what}", file=path, hint=hint)
        layout = detect_text_layout(path, TextFormat())
    except OSError as err:
        raise PipelineError(f"cannot read {what}: {err.strerror or err}", file=path, hint=hint) from None
    except PipelineError as err:  # the logs' hint names ingest.csv_delimiter, which does not apply to this file
        raise PipelineError(err.message, file=path, row=err.row, column=err.column,
                            hint=f"separate the columns by one of , ; tab | or blanks; {hint}") from None
    # the whole file's encoding, not only its first lines' (a cp1252 byte may come late)
    encoding = text_encoding(data)
    text = data.decode("utf-8-sig" if encoding == "utf-8" else encoding)
    names = [n.strip() for n in layout.names]
    missing = [c for c in required if c not in names]
    if missing:
        raise PipelineError(f"missing column(s) {missing}; columns: {names} (read as {layout.describe()})", file=path, hint=hint)
    check_duplicated(names, required, path)
    rows: list[list[str]] = []
    lines: list[int] = []
    seen = 0
    # split on '\n' only: str.splitlines would also break at a latin-1 0x85 or a form feed
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.rstrip("\r")
        if not line.strip():
            continue
        seen += 1
        if seen <= layout.skip:  # the header and the units row
            continue
        fields = line.split() if layout.delimiter == "whitespace" else line.split(layout.delimiter)
        if len(fields) != len(names):
            raise PipelineError(f"row has {len(fields)} fields but the header has {len(names)}", file=path, row=len(rows) + 1,
                                hint=f"line {number} of the file, read as {layout.describe()}; {hint}")
        rows.append([f.strip().strip('"').strip() for f in fields])
        lines.append(number)
    cells = {name: [r[j] for r in rows] for j, name in enumerate(names)}
    return RoadTable(path, what, layout, cells, np.asarray(lines, dtype=int))


def _file_key(path: str | Path | None) -> tuple | None:
    """What a parse of ``path`` is cached under: its resolved path, size and modification time
    (so an edited file is read anew); None when it cannot be stat'ed (then it is not cached,
    and reading it raises the error)."""
    if not path:
        return None
    try:
        st = Path(path).stat()
    except OSError:
        return None
    return str(Path(path).resolve()), st.st_size, st.st_mtime_ns


#: roads built by road_from_config in this process, by the section, the frame and the files' keys
_ROADS: dict[tuple, Road] = {}
_ROADS_MAX = 8


def road_from_config(cfg, frame=None) -> Road:
    """The road of the ``road`` section of params.yaml, built once per process and files' state.

    A ``centreline_file`` or ``road_file`` is parsed once per process while its size and
    modification time are unchanged: the ingest's workers and every stage ask for the road
    again, and a lab's 20,000-vertex centreline need not be read per run.

    Parameters
    ----------
    cfg : pipeline.road.config.Config
        The ``road`` section.
    frame : FrameConfig, optional
        The ``ingest.frame`` section: a ``centreline_file`` is in the logs' coordinates and is
        transformed like them (a mirrored frame turns left curves into right ones).

    Returns
    -------
    Road
        Shared between callers of this process: do not modify it.
    """
    key = _road_key(cfg, frame)
    road = _ROADS.get(key) if key is not None else None
    if road is None:
        road = _build_road(cfg, frame)
        if key is not None:
            if len(_ROADS) >= _ROADS_MAX:
                _ROADS.pop(next(iter(_ROADS)))
            _ROADS[key] = road
    return road


def _road_key(cfg, frame) -> tuple | None:
    used = cfg.centreline_file or cfg.road_file
    file_key = _file_key(used)
    if used and file_key is None:
        return None
    if not hasattr(cfg, "model_dump_json") or not (frame is None or hasattr(frame, "model_dump_json")):
        return None  # a stand-in section (tests): its content is not a reliable key
    return cfg.model_dump_json(), None if frame is None else frame.model_dump_json(), file_key


def _build_road(cfg, frame=None) -> Road:
    if cfg.centreline_file:
        return road_from_centreline(load_centreline(cfg.centreline_file, frame), cfg.centreline_smoothing_m,
                                    cfg.centreline_curvature_threshold, cfg.centreline_min_curve_m,
                                    file=cfg.centreline_file)
    if cfg.road_file:
        return load_road(cfg.road_file, clothoid_m=cfg.clothoid_m)
    return default_road(cfg.directions, cfg.radius_m, cfg.clothoid_m, cfg.arc_m, cfg.straight_m)


def check_road_files(cfg, frame=None) -> Road:
    """Read and check the road's files once, before any run is read; call it at a stage's entry.

    A bad ``road.centreline_file`` or ``road.road_file`` concerns every run: raised here it is
    one error naming the file, the row, the column and the text, instead of the same failure
    once per run from the workers. The road built is kept (:func:`road_from_config`), so the
    check costs no second parse in this process.

    Parameters
    ----------
    cfg : pipeline.road.config.Config
        The ``road`` section.
    frame : FrameConfig, optional
        The ``ingest.frame`` section (as the stage passes it to :func:`road_from_config`).

    Returns
    -------
    Road
        The road, for a stage that uses it in this process.

    Raises
    ------
    PipelineError
        The first problem of the file (the file's own error), or a file that is not found.
    """
    for name in ("centreline_file", "road_file"):
        value = getattr(cfg, name)
        if value and not Path(value).is_file():
            raise PipelineError(f"road.{name} not found", file=value,
                                hint=f"set road.{name} in params.yaml to an existing file (relative to the folder hsc runs in)")
        if cfg.centreline_file:
            break  # a centreline overrides road_file, which is then not read
    return road_from_config(cfg, frame)
