"""Coordinate frames: a lab's world frame -> the pipeline's frame (METHOD.md section 2).

The transform of ``ingest.frame: {origin_m: [x0, y0], rotation_deg: a, mirror_y: m}`` is, in
this order,

1. shift: ``(x, y) <- (x - x0, y - y0)`` (``origin_m`` is the pipeline origin in the lab's coordinates);
2. mirror (``mirror_y: true``, a left-handed frame such as CARLA / Unreal's): ``y <- -y``, ``psi <- -psi``;
3. rotate counter-clockwise by ``a``: ``(x, y) <- (x cos a - y sin a, x sin a + y cos a)``, ``psi <- psi + a``.

It is applied alike to the logs' x, y, psi (after their unit, scale and sign) and to the
vertices of ``road.centreline_file``, so station and lateral come out the same whatever the
lab's frame, and lateral / curvature / heading get the pipeline's left-positive signs.
"""

from __future__ import annotations

import math

import numpy as np


def to_pipeline_frame(x: np.ndarray, y: np.ndarray, psi: np.ndarray | None = None,
                      origin_m: tuple[float, float] = (0.0, 0.0), rotation_deg: float = 0.0,
                      mirror_y: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(x, y, psi)`` of the lab's frame in the pipeline's frame (shift, mirror, rotate; see module doc).

    Example: ``to_pipeline_frame(np.array([1.0]), np.array([0.0]), rotation_deg=90)`` gives ``x = 0, y = 1``.
    """
    dx = np.asarray(x, dtype=float) - origin_m[0]
    dy = np.asarray(y, dtype=float) - origin_m[1]
    if mirror_y:
        dy = -dy
        psi = None if psi is None else -np.asarray(psi, dtype=float)
    if rotation_deg:
        a = math.radians(rotation_deg)
        c, s = math.cos(a), math.sin(a)
        dx, dy = dx * c - dy * s, dx * s + dy * c
        psi = None if psi is None else np.asarray(psi, dtype=float) + a
    return dx, dy, psi


def is_identity(frame) -> bool:
    """True when ``frame`` (an ``ingest.frame`` section or None) changes nothing."""
    return frame is None or (tuple(frame.origin_m) == (0.0, 0.0) and frame.rotation_deg == 0 and not frame.mirror_y)
