"""The base of every params.yaml section model (kept apart so that no import circle forms)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StageConfig(BaseModel):
    """Base of every params.yaml section: unknown keys are errors, values are immutable."""

    # a non-finite float (.inf, .nan) would silently disable a check (e.g. the sampling-rate
    # tolerance): refused, naming the key
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)
