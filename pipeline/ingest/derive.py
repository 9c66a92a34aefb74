"""Road-derived channels: station, lateral and curvature from x, y and the road geometry.

``station`` and ``lateral`` come from projecting the car's world position on the centreline
(:meth:`Road.to_road`); ``curvature`` is the road's curvature at the car's station
(:meth:`Road.curvature`), so it has the road's sign convention (positive in a left curve).
A logged channel is never replaced.
"""

from __future__ import annotations

import numpy as np

from pipeline.road.geometry import Road


def derive_road_channels(channels: dict[str, np.ndarray], road: Road, wanted: list[str]) -> dict[str, np.ndarray]:
    """The channels of ``wanted`` (a subset of station, lateral, curvature) computed from the log.

    ``channels`` holds the logged canonical channels in SI units; station/lateral need x and
    y, curvature needs station (logged or derived here).
    """
    out: dict[str, np.ndarray] = {}
    if "station" in wanted or "lateral" in wanted:
        station, lateral = road.to_road(channels["x"], channels["y"])
        if "station" in wanted:
            out["station"] = station
        if "lateral" in wanted:
            out["lateral"] = lateral
    if "curvature" in wanted:
        station = out["station"] if "station" in out else channels["station"]
        out["curvature"] = np.asarray(road.curvature(station), dtype=float)
    return out
