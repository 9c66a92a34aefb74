from typing import Literal

from pydantic import Field

from pipeline._config_base import StageConfig


class ChannelMapping(StageConfig):
    """Where a canonical channel is in a lab's log, in which unit, and how to map it (unit, then scale, then sign)."""

    column: str | None = Field(None, description="column (or MATLAB variable) name in the raw log; null = the channel's canonical name (or the preset's)")
    unit: str | None = Field(None, description="unit of the raw column, e.g. rad, deg, m, km, Nm, s, ms; null = the canonical unit (or the preset's)")
    scale: float = Field(1.0, description="factor applied after the unit conversion (e.g. a gear ratio)")
    sign: Literal[1, -1] = Field(1, description="-1 flips the sign after scaling (e.g. a lab's steering positive clockwise)")


class FrameConfig(StageConfig):
    """The logs' world frame -> the pipeline's frame: shift, then mirror, then rotate (pipeline.road.frame)."""

    origin_m: tuple[float, float] = Field((0.0, 0.0), description="the pipeline's origin in the logs' coordinates, subtracted first [m]")
    rotation_deg: float = Field(0.0, description="counter-clockwise rotation applied last to x, y (and added to psi) [deg]")
    mirror_y: bool = Field(False, description="negate y and psi after the shift (a left-handed frame, e.g. CARLA / Unreal)")


class Config(StageConfig):
    """Ingest of raw simulator logs into canonical Parquet runs (METHOD.md section 2)."""

    out_dir: str = Field("data/processed/runs", description="folder of the canonical Parquet runs")
    preset: Literal["joan"] | None = Field(None, description="a simulator's log layout: joan = the JOAN data recorder's CSV (column map, time format, CARLA frame; docs/ingest.md); ingest.columns and ingest.frame entries override it")
    columns: dict[str, ChannelMapping] = Field(default_factory=dict, description="canonical channel -> {column, unit, scale, sign}; channels not listed are read under their canonical name and unit")
    frame: FrameConfig = Field(default_factory=FrameConfig, description="the logs' world frame: {origin_m: [x0, y0], rotation_deg, mirror_y}, applied to x, y, psi and to road.centreline_file")
    sample_rate_hz: float = Field(100.0, gt=0, description="declared sampling rate of the logs [Hz]")
    sample_rate_tolerance: float = Field(0.05, gt=0, lt=1, description="relative deviation of the median sampling rate from the declared one that is an error")
    max_gap_s: float = Field(0.2, gt=0, description="longest run of missing (NaN) samples in a channel that is interpolated; longer is an error [s]")
    float32: bool = Field(True, description="store channels as float32 (time and station stay float64)")
    workers: int = Field(0, ge=0, description="parallel worker processes; 0 = number of cores")
    csv_delimiter: str = Field("auto", pattern=r"^(auto|whitespace|.)$", description="field separator of text logs: auto (detected from the header: , ; tab | or whitespace), whitespace, or one character")
    decimal: Literal["auto", ".", ","] = Field("auto", description="decimal mark of text logs; auto = ',' when the separator is not ',' and numbers are written with a comma")
    units_row: bool | None = Field(None, description="text logs have a row of units under the header; null = detected (a first row with no number)")
    column_names: list[str] | None = Field(None, description="column names of header-less text logs (the first line is then data); null = the first line is the header")
    missing_values: list[str] = Field(["", ".", "NaN", "nan", "NA"], description="cells of text logs that mean a missing sample (SimCreator/SimObserver .dat write '.')")
    time_format: Literal["number", "clock", "datetime"] = Field("number", description="how t is written: number (in t's unit), clock (HHMMSS plus microseconds, strftime %H%M%S%f) or datetime (ISO 8601, e.g. 2020-06-01 14:25:30.123456)")
    max_abs_lateral_m: float = Field(10.0, gt=0, description="a logged or derived |lateral| beyond this is an error (a wrong unit, frame or road) [m]")
    max_steer_rad: float = Field(3.1416, gt=0, description="a steering-wheel angle declared in rad whose 99th percentile of |steer| exceeds this is taken to be in degrees (an error) [rad]")
    max_yaw_rate_rad_s: float = Field(1.5, gt=0, description="a heading declared in rad whose 99th percentile of |d psi/dt| exceeds this is taken to be in degrees (an error) [rad/s]")
