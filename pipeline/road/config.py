from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Road geometry (METHOD.md section 3): the default 12-curve road unless a road file is given."""

    road_file: str | None = Field(None, description="CSV of curves (start_station, end_station, direction, radius); null = default road")
    centreline_file: str | None = Field(None, description="CSV of the road's centreline vertices x, y [m] in the logs' coordinates and driving order (e.g. every 0.5 m); station/lateral by projection on it, curves from its curvature; overrides road_file and the default road")
    centreline_smoothing_m: float = Field(5.0, ge=0, description="window of the order-2 Savitzky-Golay smoothing of the centreline's curvature (0 = none) [m]")
    centreline_curvature_threshold: float = Field(1e-4, gt=0, description="|curvature| of the smoothed centreline above which the road is in a curve [1/m]")
    centreline_min_curve_m: float = Field(50.0, gt=0, description="shortest stretch above the threshold that is a curve of the centreline [m]")
    speed_mps: float = Field(22.22, gt=0, description="fixed driving speed V [m/s] (80 km/h)")
    lane_width_m: float = Field(3.6, gt=0, description="width of the single lane [m]")
    car_width_m: float = Field(1.8, gt=0, description="width of the car [m]")
    radius_m: float = Field(204.0, gt=0, description="radius of every curve's arc [m]")
    clothoid_m: float = Field(40.0, ge=0, description="length of the entry and of the exit clothoid [m]")
    arc_m: float = Field(53.3, gt=0, description="length of the constant-radius arc [m]")
    straight_m: float = Field(240.0, gt=0, description="length of each straight [m]")
    directions: str = Field("LRRLRLLRLRRL", pattern="^[LR]+$", description="curve directions in road order (L = left, R = right)")
