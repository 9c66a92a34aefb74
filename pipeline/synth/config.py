from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Synthetic thesis-scale experiment generated with the simulation (labelled synthetic)."""

    seed: int = Field(2020, description="random seed; the dataset is a deterministic function of it")
    out_dir: str = Field("data/raw/synthetic", description="folder of the synthetic raw logs, runs.csv and participants.csv")
