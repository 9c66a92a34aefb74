"""Stage: hcr. Reference trajectories (HCR) from day-1 driving."""

from pipeline.hcr.hcr import (
    CurveProfiles,
    Profile,
    centreline_profile,
    class_average_profile,
    curve_profiles,
    personalised_profile,
    profile_grid,
    road_reference,
)

__all__ = [
    "CurveProfiles", "Profile", "centreline_profile", "class_average_profile", "curve_profiles",
    "personalised_profile", "profile_grid", "road_reference",
]
