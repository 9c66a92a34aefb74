from typing import Literal

from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Segmentation of each curve into prepositioning and curve phase (METHOD.md section 3)."""

    prepositioning_s: float = Field(5.0, gt=0, description="duration of the prepositioning phase before curve start [s]")
    curve_s: float = Field(6.0, gt=0, description="duration of the curve phase from curve start [s] (curve_window: fixed_s)")
    curve_start: Literal["clothoid_start", "arc_start"] = Field("clothoid_start", description="choice (METHOD.md section 3): the instant the curve phase starts (and the prepositioning phase ends): the start of the entry clothoid (clothoid_start), or the start of the constant-radius arc (arc_start)")
    curve_window: Literal["fixed_s", "to_curve_end"] = Field("fixed_s", description="choice (METHOD.md section 3): end of the curve phase: curve_s seconds after its start (fixed_s), or where the car reaches the curve's end, the end of the exit clothoid (to_curve_end)")
    source: str = Field("road", pattern="^(road|curvature)$", description="where curve starts come from: the road geometry, or the logged curvature alone")
    curvature_threshold: float = Field(1e-4, gt=0, description="|curvature| above which the car is in a curve (curvature source) [1/m]")
    min_curve_length_m: float = Field(50.0, gt=0, description="shortest stretch above the threshold that counts as a curve (curvature source) [m]")
    onset: str = Field("extrapolate", pattern="^(extrapolate|threshold)$", description="curvature source: curve start/end where the straight-line fit of |curvature| on the clothoid edge reaches 0 (extrapolate), or at the threshold crossing itself (threshold)")
    onset_fit_fraction: float = Field(0.9, gt=0, le=1, description="curvature source, extrapolate: fit the edge on samples from the threshold up to this fraction of the curve's peak |curvature|")
