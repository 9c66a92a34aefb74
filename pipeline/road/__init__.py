"""Road geometry: the curves, curvature along the centreline, and station <-> world mapping.

Public names are imported on first use (pipeline._lazy): loading params.yaml imports
``pipeline.road.config``, which must not pull pandas into every command's start-up.
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {"pipeline.road.geometry": ["Road", "default_road", "load_road", "road_from_config"]})
