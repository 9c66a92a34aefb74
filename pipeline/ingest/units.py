"""Units of raw log columns: an explicit table per physical dimension, converted to SI.

Each canonical channel has one dimension (from its unit in :data:`pipeline.schema.CHANNELS`).
A raw column's declared unit must be one of that dimension's units; an unknown unit, or a
unit of another dimension (``deg`` for ``station``), is an error naming the channel.
"""

from __future__ import annotations

import math

from pipeline.errors import PipelineError
from pipeline.schema import CHANNELS

#: unit -> factor to the canonical (SI) unit, per physical dimension.
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9, "min": 60.0},
    "length": {"m": 1.0, "km": 1e3, "cm": 1e-2, "mm": 1e-3},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0, "mrad": 1e-3},
    "curvature": {"1/m": 1.0, "rad/m": 1.0, "1/km": 1e-3},
    "torque": {"Nm": 1.0, "mNm": 1e-3, "Ncm": 1e-2, "kNm": 1e3},
}
#: other spellings accepted for a unit (case matters: mNm is not MNm).
ALIASES: dict[str, str] = {
    "sec": "s", "second": "s", "seconds": "s", "msec": "ms", "µs": "us",
    "meter": "m", "metre": "m", "meters": "m", "metres": "m",
    "degree": "deg", "degrees": "deg", "radian": "rad", "radians": "rad",
    "m^-1": "1/m", "km^-1": "1/km",
    "N m": "Nm", "N*m": "Nm", "N.m": "Nm", "N·m": "Nm", "mN m": "mNm", "mN*m": "mNm", "N cm": "Ncm", "kN m": "kNm",
}
#: canonical unit of a channel -> its dimension
_DIMENSION_OF_SI_UNIT = {"s": "time", "m": "length", "rad": "angle", "1/m": "curvature", "Nm": "torque"}


def dimension_of_channel(channel: str) -> str:
    return _DIMENSION_OF_SI_UNIT[CHANNELS[channel].unit]


def canonical_unit(unit: str) -> str:
    text = unit.strip()
    return ALIASES.get(text, text)


def factor_to_si(channel: str, unit: str, file: str | None = None, column: str | None = None) -> float:
    """Factor that converts ``unit`` to the canonical unit of ``channel``; errors name both."""
    dim = dimension_of_channel(channel)
    name = canonical_unit(unit)
    if name in UNITS[dim]:
        return UNITS[dim][name]
    allowed = ", ".join(UNITS[dim])
    other = next((d for d, table in UNITS.items() if name in table), None)
    where = f"channel '{channel}'" + (f" (column '{column}')" if column and column != channel else "")
    if other is not None:
        raise PipelineError(
            f"unit '{unit}' of {where} is a{'n' if other[0] in 'aeiou' else ''} {other}, but {channel} is a {dim}",
            file=file, column=channel, hint=f"declare one of: {allowed} (ingest.columns in params.yaml)",
        )
    raise PipelineError(
        f"unknown unit '{unit}' for {where}",
        file=file, column=channel, hint=f"units for a {dim}: {allowed} (ingest.columns in params.yaml)",
    )
