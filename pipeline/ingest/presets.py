"""Presets: the log layout of a known simulator (``ingest.preset``).

JOAN (tud-hri/joan, the TU Delft Haptics Lab's CARLA-based simulator), checked against its
source at commit 19d668f58ecc04bbd4f46311f60ab0fef3ec2fb9 (``modules/datarecorder/
datarecorder_process.py``; also 9df0bfc9b9273e2b39276686d942f251ac22eadd) and the modules it
records:

* The data recorder writes a header ``', '.join('.'.join(path) for path in variables)`` where a
  path is the module's name (``JOANModules.__str__``: ``Carla Interface``, ``Hardware
  Manager``, ...) followed by attribute / dict-key names, and one row per tick
  ``', '.join(str(value))``. A list-valued property (e.g. the ego vehicle's ``transform``)
  is one header name but ``str(list)`` = ``[a, b, c]``: several fields; :func:`read_joan_log`
  expands it to ``name.0``, ``name.1``, ... (booleans are written ``True`` / ``False``).
* ``Carla Interface.agents.<ego>.transform`` = ``[x, y, z, yaw, pitch, roll]`` of the CARLA
  actor (``carlainterface_agentclasses``: ``location.x/y/z``, ``rotation.yaw/pitch/roll``):
  metres and degrees in CARLA's (Unreal's) left-handed frame (x forward, y right, yaw
  clockwise seen from above) -> ``frame.mirror_y: true``.
* ``Hardware Manager.inputs.<wheel>.steering_angle`` [rad] and ``.measured_torque`` [Nm] of the
  SensoDrive wheel (``hardwaremanager_sharedvariables.SensoDriveSharedVariables``). The ego
  vehicle steers CARLA with ``steer = steering_angle / radians(450)`` and CARLA's steer is
  positive to the RIGHT, so the angle is positive clockwise -> ``sign: -1``; the measured
  torque is taken in the same (clockwise) sense (the source does not state it; check one log).
* Time: every module's shared variables have ``time`` (``core/module_process.py``:
  ``time.time_ns() - t_start``, a float in ns) -> ``Carla Interface.time`` in ``ns``. The
  older recorder (``modules/datarecorder/action/datawriter.py``) wrote a first column
  ``time`` = ``timestamp.strftime('%H%M%S%f')``, a clock string -> ``time_format: clock``.

Agent and wheel names are chosen by the experimenter, so the preset matches them with ``*``;
a pattern matching two columns is an error naming both (map the channel in ingest.columns).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

from pipeline.errors import PipelineError

#: JOAN_COLUMNS[channel] = the candidates (column pattern, unit, sign, time format), first present wins.
JOAN_COLUMNS: dict[str, list[tuple[str, str, int, str]]] = {
    "t": [("Carla Interface.time", "ns", 1, "number"), ("time", "s", 1, "clock")],
    "x": [("Carla Interface.agents.*.transform.0", "m", 1, "number")],
    "y": [("Carla Interface.agents.*.transform.1", "m", 1, "number")],
    "psi": [("Carla Interface.agents.*.transform.3", "deg", 1, "number")],
    "steer": [("Hardware Manager.inputs.*.steering_angle", "rad", -1, "number")],
    "torque_driver": [("Hardware Manager.inputs.*.measured_torque", "Nm", -1, "number")],
}
#: the frame of JOAN's (CARLA's) coordinates
JOAN_FRAME = {"origin_m": (0.0, 0.0), "rotation_deg": 0.0, "mirror_y": True}


def _fields_of_first_row(line: str) -> list[int]:
    """Number of values each header field holds in a data row (``[a, b]`` holds 2)."""
    counts = []
    for token in re.finditer(r"\s*\[[^\]]*\]|[^,]+", line):
        text = token.group(0).strip().strip('"')
        counts.append(text.count(",") + 1 if text.startswith("[") else 1)
    return counts


def read_joan_log(path: Path, columns: Iterable[str] | None, text_columns: set[str] = frozenset()):
    """A JOAN data-recorder CSV: header ``a.b, c.d``, rows of ``str()`` values, lists expanded."""
    from pipeline.ingest.columns import _arrow_to_numpy, _wanted, check_duplicated

    data = Path(path).read_bytes()
    first_nl = data.find(b"\n")
    header = data[:first_nl if first_nl >= 0 else None].decode("utf-8-sig", errors="replace").rstrip("\r")
    body = data[first_nl + 1:] if first_nl >= 0 else b""
    names = [h.strip().strip('"') for h in header.split(",")]
    second_nl = body.find(b"\n")
    first_row = body[:second_nl if second_nl >= 0 else None].decode("utf-8", errors="replace").rstrip("\r")
    if not first_row.strip():
        raise PipelineError("the log has no samples", file=path, hint="re-export the log from the simulator")
    counts = _fields_of_first_row(first_row)
    if len(counts) != len(names):
        raise PipelineError(f"the first row has {len(counts)} values but the header {len(names)} names (not a JOAN data-recorder file?)",
                            file=path, row=1, hint="check ingest.preset (joan reads the JOAN data recorder's CSV)")
    expanded = [n if k == 1 else f"{n}.{i}" for n, k in zip(names, counts) for i in range(k)]
    wanted = _wanted(columns, expanded)
    check_duplicated(expanded, wanted, path)
    body = body.translate(None, b'[]"').replace(b", ", b",")  # lists become plain fields
    types = {c: (pa.string() if c in text_columns else pa.float64()) for c in wanted}
    try:
        table = pacsv.read_csv(pa.BufferReader(body), read_options=pacsv.ReadOptions(column_names=expanded),
                               convert_options=pacsv.ConvertOptions(include_columns=wanted, column_types=types,
                                                                    null_values=["", "None", "nan"],
                                                                    strings_can_be_null=True))
    except pa.ArrowInvalid as err:
        raise PipelineError(f"cannot parse the JOAN log: {err}", file=path,
                            hint="every row must hold the header's values (a list-valued column the same length in every row)") from None
    out = {c: table.column(c).to_numpy(zero_copy_only=False) if c in text_columns else _arrow_to_numpy(table.column(c))
           for c in wanted}
    return out, expanded


def clock_to_seconds(values: np.ndarray) -> np.ndarray:
    """Seconds of clock stamps ``HHMMSSffffff`` (strftime ``%H%M%S%f``), over midnight continued.

    Example: ``142530123456`` -> 14 * 3600 + 25 * 60 + 30.123456 = 51930.123456 s.
    """
    v = np.asarray(values, dtype=float)
    whole = np.floor(v + 0.5)
    hh, rest = np.divmod(whole, 1e10)
    mm, rest = np.divmod(rest, 1e8)
    ss, us = np.divmod(rest, 1e6)
    seconds = hh * 3600 + mm * 60 + ss + us * 1e-6
    seconds[~np.isfinite(v)] = np.nan
    wraps = np.concatenate([[0], np.cumsum(np.diff(seconds) < -43200)])  # past midnight
    return seconds + 86400.0 * wraps


def datetime_to_seconds(values: np.ndarray) -> np.ndarray:
    """Seconds since the first stamp of ISO 8601 date-times (``str(datetime)``); unparseable -> NaN."""
    import pandas as pd

    stamps = pd.to_datetime(pd.Series(values, dtype=object), errors="coerce", format="ISO8601")
    ns = stamps.to_numpy(dtype="datetime64[ns]").astype("int64").astype(float)
    ns[stamps.isna().to_numpy()] = np.nan
    return (ns - np.nanmin(ns)) * 1e-9 if np.isfinite(ns).any() else ns
