from typing import Literal

from pydantic import Field, model_validator

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Rule-based 7-class trajectory classifier (METHOD.md section 4)."""

    band_m: float = Field(0.1, gt=0, description="half-width of the centreline band [m]")
    hysteresis_m: float = Field(0.01, ge=0, description="width of the hysteresis zone centred on each band edge: the car is on a side once |lateral| > band_m + hysteresis_m/2 and back in the band once |lateral| < band_m - hysteresis_m/2 (0 = plain thresholds) [m]")
    lead_in_s: float = Field(1.0, ge=0, description="seconds before curve start over which the band state is tracked, so that the hysteresis state at curve start is known (0 = from the curve-start sample alone) [s]")
    off_road_car_fraction: float = Field(0.5, description="off road when |lateral| > lane_width_m/2 + off_road_car_fraction * car_width_m (0.5 = the whole car outside the lane, -0.5 = a wheel on the lane edge)")
    max_sample_gap_s: float = Field(0.05, gt=0, description="a time step between samples of the curve phase longer than this means missing samples: the curve is unclassified [s]")
    band_entry: Literal["first_side_left", "literal_table"] = Field("first_side_left", description="choice (METHOD.md section 4): a car inside the band at curve start takes as entry side the side it first leaves the band to (first_side_left), or is class 4 unless it later crosses the band from one side to the other, then as first_side_left (literal_table: the thesis's table, entry 'in band' = class 4)")
    many_transitions: Literal["severe_class", "unclassified"] = Field("severe_class", description="choice (METHOD.md section 4): a curve with 3 or more transitions is class 1 / 7 as with 2 (severe_class), or class 0 with reason many_transitions (unclassified; the thesis's table defines the severe classes by 2 transitions)")
    dominant_tie: Literal["later_run_then_lower", "unresolved"] = Field("later_run_then_lower", description="choice (METHOD.md section 4): a tie of the dominant class goes to the class more frequent in the later run, then to the lower class number (later_run_then_lower), or stays unresolved: dominant class 0, label e.g. R0L5 (unresolved)")

    @model_validator(mode="after")
    def _hysteresis_inside_band(self):
        if self.hysteresis_m / 2 >= self.band_m:
            raise ValueError("hysteresis_m/2 must be smaller than band_m")
        return self
