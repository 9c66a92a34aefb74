"""Stage: hcr. Reference trajectories (HCR) from day-1 driving.

Public names are imported on first use (pipeline._lazy).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.hcr.profiles': ['CurveProfiles', 'Profile', 'centreline_profile', 'class_average_profile', 'curve_profiles', 'personalised_profile', 'profile_grid', 'road_reference'],
})
