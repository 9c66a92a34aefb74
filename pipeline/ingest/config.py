from pydantic import Field

from pipeline._config_base import StageConfig


class ChannelMapping(StageConfig):
    """Where a canonical channel is in a lab's log and in which unit."""

    column: str = Field(description="column (or MATLAB variable) name in the raw log")
    unit: str = Field(description="unit of the raw column, e.g. rad, deg, m, km, Nm, s, ms")


class Config(StageConfig):
    """Ingest of raw simulator logs into canonical Parquet runs (METHOD.md section 2)."""

    out_dir: str = Field("data/processed/runs", description="folder of the canonical Parquet runs")
    columns: dict[str, ChannelMapping] = Field(default_factory=dict, description="canonical channel -> {column, unit}; channels not listed are read under their canonical name and unit")
    sample_rate_hz: float = Field(100.0, gt=0, description="declared sampling rate of the logs [Hz]")
    sample_rate_tolerance: float = Field(0.05, gt=0, lt=1, description="relative deviation of the median sampling rate from the declared one that is an error")
    max_gap_s: float = Field(0.2, gt=0, description="longest run of missing (NaN) samples in a channel that is interpolated; longer is an error [s]")
    float32: bool = Field(True, description="store channels as float32 (time and station stay float64)")
    workers: int = Field(0, ge=0, description="parallel worker processes; 0 = number of cores")
    csv_delimiter: str = Field(",", min_length=1, max_length=1, description="field separator of CSV logs")
    max_steer_rad: float = Field(3.1416, gt=0, description="a steering-wheel angle declared in rad whose 99th percentile of |steer| exceeds this is taken to be in degrees (an error) [rad]")
    max_yaw_rate_rad_s: float = Field(1.5, gt=0, description="a heading declared in rad whose 99th percentile of |d psi/dt| exceeds this is taken to be in degrees (an error) [rad/s]")
