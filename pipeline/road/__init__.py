"""Road geometry: the curves, curvature along the centreline, and station <-> world mapping."""

from pipeline.road.geometry import Road, default_road, load_road, road_from_config

__all__ = ["Road", "default_road", "load_road", "road_from_config"]
