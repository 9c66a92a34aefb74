from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Segmentation of each curve into prepositioning and curve phase (METHOD.md section 3)."""

    prepositioning_s: float = Field(5.0, gt=0, description="duration of the prepositioning phase before curve start [s]")
    curve_s: float = Field(6.0, gt=0, description="duration of the curve phase from curve start [s]")
    source: str = Field("road", pattern="^(road|curvature)$", description="where curve starts come from: the road geometry, or the logged curvature alone")
    curvature_threshold: float = Field(1e-4, gt=0, description="|curvature| above which the car is in a curve (curvature source) [1/m]")
    min_curve_length_m: float = Field(50.0, gt=0, description="shortest stretch above the threshold that counts as a curve (curvature source) [m]")
    onset: str = Field("extrapolate", pattern="^(extrapolate|threshold)$", description="curvature source: curve start/end where the straight-line fit of |curvature| on the clothoid edge reaches 0 (extrapolate), or at the threshold crossing itself (threshold)")
    onset_fit_fraction: float = Field(0.9, gt=0, le=1, description="curvature source, extrapolate: fit the edge on samples from the threshold up to this fraction of the curve's peak |curvature|")
