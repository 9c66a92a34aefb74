"""Three lab experiments unlike the thesis's, generated with a known truth (issue 23).

Each shape is what a lab writes into a project made by ``hsc init``: its params (factor names,
levels, groups, roles, sessions, log columns and units), its logs (SYNTHETIC, made here), its
runs.csv, participants.csv and questionnaires.csv. The logs are simple closed-form drives of a
4-curve road (a sine of lateral offset, steering proportional to the road's curvature), whose
driver torque is constant over each curve's stretch of road (from the middle of the straight
before the curve to the middle of the straight after it). Since both phases of a curve lie in
that stretch, the mean |T_driver| of either phase is exactly that constant, so the condition
table's ``driver_torque_nm`` is known in advance: the median over the participant's curves of
one direction of those constants (:func:`truth_table`). The constants are multiples of 2^-12,
exact in float32 (the canonical runs' storage) and after any unit conversion used here.

``tests/fixtures/lab_shapes/make_data.py`` writes the truth's left-curve table of each shape
to ``<shape>_data.csv``; ``make_fixtures.R`` fits it with afex (and emmeans for the
three-within shape). The tests check the pipeline against both.

* ``reference_gain``: within ``reference`` (inner, centre, outer) x ``gain`` (0.25, 0.75), one
  group, no manual session (the haptic session is day 1), torques logged in N cm, numeric
  participant ids, 50 Hz, roles: gain only (the Friedman tests run across the first factor).
* ``two_groups_world``: 2 unequal groups (novice 5, expert 3), ``hcr`` (centre, wide, cut) x
  ``ff`` (0.2, 0.5, 0.8), a manual session, logs in a world frame rotated by 143 degrees with
  ``;``, decimal commas, a units row, cp1252 and CRLF, the centreline in the same format;
  roles reference = hcr, gain = ff; Friedman across ff by option.
* ``three_within``: ``reference`` (low, mid, high) x ``gain`` (0.3, 0.9) x ``visibility``
  (day, night), 2 groups (young 4, older 5), a manual session, plain CSV; roles reference =
  reference, gain = gain.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

V = 22.22
RATE_HZ = 50.0
DIRECTIONS = "LRLR"
GRID = 4096.0  # torque constants are multiples of 1/GRID Nm: exact in float32


@dataclass(frozen=True)
class Shape:
    name: str
    within: dict[str, list]
    groups: dict[str, list[str]]  # group -> participant ids
    roles: dict[str, str | None]
    manual_session: bool
    haptic_day: int
    friedman_across: str | None = None
    text_format: str = "plain"  # plain | lab (';', decimal ',', units row, cp1252, CRLF)
    world_rotation_deg: float | None = None
    torque_unit: str = "Nm"
    columns: dict[str, tuple[str, str]] = field(default_factory=dict)  # channel -> (column, unit)
    seed: int = 0

    @property
    def factors(self) -> list[str]:
        return list(self.within)

    @property
    def participants(self) -> list[tuple[str, str]]:
        return [(p, g) for g, ps in self.groups.items() for p in ps]

    def conditions(self) -> list[dict]:
        return [dict(zip(self.factors, combo)) for combo in itertools.product(*self.within.values())]

    def training_condition(self) -> dict:
        return {f: levels[0] for f, levels in self.within.items()}

    @property
    def friedman_factor(self) -> str:
        return self.friedman_across or self.roles.get("reference") or self.factors[0]


SHAPES = {
    "reference_gain": Shape(
        "reference_gain", {"reference": ["inner", "centre", "outer"], "gain": [0.25, 0.75]},
        {"drivers": ["101", "102", "103", "104", "105", "106", "107"]}, {"reference": None, "gain": "gain"},
        manual_session=False, haptic_day=1, torque_unit="N cm",
        columns={"t": ("time_s", "s"), "steer": ("wheel_angle", "rad"), "torque_driver": ("T_driver_Ncm", "N cm"),
                 "torque_hsc": ("T_hsc_Ncm", "N cm"), "torque_ff": ("T_ff_Ncm", "N cm"), "torque_fb": ("T_fb_Ncm", "N cm")},
        seed=11),
    "two_groups_world": Shape(
        "two_groups_world", {"hcr": ["centre", "wide", "cut"], "ff": [0.2, 0.5, 0.8]},
        {"novice": ["n1", "n2", "n3", "n4", "n5"], "expert": ["e1", "e2", "e3"]}, {"reference": "hcr", "gain": "ff"},
        manual_session=True, haptic_day=2, friedman_across="ff", text_format="lab", world_rotation_deg=143.0,
        columns={"t": ("Zeit", "ms"), "x": ("PosX", "m"), "y": ("PosY", "m"), "steer": ("Lenkwinkel", "deg"),
                 "torque_driver": ("Moment_Fahrer", "Nm"), "torque_hsc": ("Moment_HSC", "Nm"),
                 "torque_ff": ("Moment_FF", "Nm"), "torque_fb": ("Moment_FB", "Nm")},
        seed=23),
    "three_within": Shape(
        "three_within", {"reference": ["low", "mid", "high"], "gain": [0.3, 0.9], "visibility": ["day", "night"]},
        {"young": ["y1", "y2", "y3", "y4"], "older": ["o1", "o2", "o3", "o4", "o5"]}, {"reference": "reference", "gain": "gain"},
        manual_session=True, haptic_day=2,
        columns={"t": ("t", "s"), "steer": ("steer", "rad"), "torque_driver": ("torque_driver", "Nm")},
        seed=37),
}


def road():
    from pipeline.road.config import Config as RoadConfig
    from pipeline.road.geometry import road_from_config

    return road_from_config(RoadConfig(directions=DIRECTIONS))


def curve_stretches(road) -> list[tuple[float, float]]:
    """Each curve's stretch of road: from the middle of the straight before it to the middle of the one after."""
    starts, ends = road.curves["station_start"].to_numpy(), road.curves["station_end"].to_numpy()
    bounds = [0.0] + [(e + s) / 2 for e, s in zip(ends[:-1], starts[1:])] + [road.length_m]
    return list(zip(bounds[:-1], bounds[1:]))


def truth_constants(shape: Shape) -> pd.DataFrame:
    """The driver torque constant [Nm] of every participant x condition x curve (measured runs only).

    Participant intercept, group shift, an effect per level of each factor, an interaction of
    the first two factors, a subject slope along the first factor (sphericity violated) and
    per-curve noise; rounded to multiples of 1/GRID and kept > 0.
    """
    rng = np.random.default_rng(shape.seed)
    rd = road()
    rows = []
    group_shift = {g: 0.05 * i for i, g in enumerate(shape.groups)}
    effects = {f: {lv: 0.04 * k * (1 + j) for k, lv in enumerate(levels)} for j, (f, levels) in enumerate(shape.within.items())}
    first, *rest = shape.factors
    for participant, group in shape.participants:
        intercept = rng.normal(0.6, 0.08)
        slope = rng.normal(0.0, 0.04)
        for condition in shape.conditions():
            k_first = shape.within[first].index(condition[first])
            inter = 0.03 * k_first * (shape.within[rest[0]].index(condition[rest[0]]) if rest else 0)
            base = (intercept + group_shift[group] + sum(effects[f][condition[f]] for f in shape.factors)
                    + inter + slope * k_first ** 2)
            for curve, direction in zip(rd.curves["curve"], rd.curves["direction"]):
                value = base + rng.normal(0.0, 0.02) + (0.01 if direction == "left" else 0.0)
                value = max(round(value * GRID), 200) / GRID
                rows.append({"participant": participant, "group": group, **condition, "curve": int(curve),
                             "direction": direction, "torque_driver_nm": value})
    return pd.DataFrame(rows)


def truth_table(shape: Shape) -> pd.DataFrame:
    """The condition table's driver torque computed from the constants by pandas: participant x
    condition x direction -> median over the curves of that direction (the same for both phases)."""
    constants = truth_constants(shape)
    keys = ["participant", "group", *shape.factors, "direction"]
    return constants.groupby(keys, sort=False)["torque_driver_nm"].median().rename("driver_torque_nm").reset_index()


def drive(shape: Shape, rd, constants: dict[int, float] | None, haptic: bool, gain: float, rng) -> pd.DataFrame:
    """Canonical channels of one run: t, station, lateral, curvature, steer, torques [SI]."""
    t = np.arange(0.0, (rd.length_m - 1.0) / V, 1.0 / RATE_HZ)
    s = V * t
    curvature = rd.curvature(s)
    amplitude, wavelength, phase = rng.uniform(0.1, 0.5), rng.uniform(300.0, 1200.0), rng.uniform(0, 2 * math.pi)
    lateral = amplitude * np.sin(2 * np.pi * s / wavelength + phase)
    steer = 42.0 * curvature + 0.01 * np.sin(2 * np.pi * s / wavelength + phase)
    out = {"t": t, "station": s, "lateral": lateral, "curvature": curvature, "steer": steer}
    if constants is None:  # a manual run or a training run: any smooth driver torque
        torque = 0.5 + 20.0 * np.abs(curvature) + 0.05 * np.sin(t)
    else:
        torque = np.empty_like(s)
        for (lo, hi), curve in zip(curve_stretches(rd), rd.curves["curve"]):
            torque[(s >= lo) & (s < hi + 1e-9)] = constants[int(curve)]
    out["torque_driver"] = torque
    if haptic:
        ff = gain * 30.0 * curvature
        fb = 0.3 * np.sin(2 * np.pi * s / 350.0 + phase) - 0.5 * lateral
        out.update(torque_ff=ff, torque_fb=fb, torque_hsc=ff + fb)
    return pd.DataFrame(out)


def _lab_text(frame: pd.DataFrame, units: list[str], path: Path) -> None:
    """``;``-separated, decimal commas, a units row, cp1252, CRLF (a German lab's export)."""
    lines = [";".join(frame.columns), ";".join(units)]
    for row in frame.itertuples(index=False):
        lines.append(";".join(repr(float(v)).replace(".", ",") for v in row))
    path.write_bytes(("\r\n".join(lines) + "\r\n").encode("cp1252"))


def write_log(shape: Shape, rd, raw: Path, name: str, df: pd.DataFrame) -> str:
    """One run's canonical channels written as the lab's log (its columns, units, text format)."""
    if shape.world_rotation_deg is not None:  # a world-frame log: station, lateral, curvature come from the centreline
        x, y = rd.to_world(df["station"].to_numpy(), df["lateral"].to_numpy())
        a = math.radians(shape.world_rotation_deg)
        df = df.assign(x=x * math.cos(a) - y * math.sin(a) + 5000.0, y=x * math.sin(a) + y * math.cos(a) - 1200.0)
        df = df.drop(columns=["station", "lateral", "curvature"])
    out = pd.DataFrame()
    units = []
    canonical_unit = {"t": "s", "station": "m", "lateral": "m", "x": "m", "y": "m", "curvature": "1/m", "steer": "rad"}
    for ch in df.columns:
        column, unit = shape.columns.get(ch, (ch, canonical_unit.get(ch, "Nm")))
        values = df[ch].to_numpy(np.float64)
        if ch == "t" and unit == "ms":
            values = values * 1000.0
        elif ch == "steer" and unit == "deg":
            values = np.degrees(values)
        elif ch.startswith("torque"):
            values = values * {"N cm": 100.0, "Nm": 1.0}[unit]
        out[column] = values
        units.append({"Nm": "N·m", "N cm": "N cm", "deg": "°"}.get(unit, unit))
    rel = f"logs/{name}.csv"
    (raw / rel).parent.mkdir(parents=True, exist_ok=True)
    if shape.text_format == "lab":
        _lab_text(out, units, raw / rel)
    else:
        out.to_csv(raw / rel, index=False, float_format="%.17g")
    return rel


def participant_runs(shape: Shape, participant: str, raw: Path, rng, by_run: dict | None = None,
                     trials: int = 1) -> list[dict]:
    """Write one participant's logs under ``raw/logs`` (a manual run when the design has a manual
    session, a training run, ``trials`` runs of every condition); returns their runs.csv rows.
    ``by_run``: (participant, *levels) -> {curve: driver torque}; without it any smooth torque."""
    rd = road()
    rows = []
    gain_factor = shape.roles.get("gain")
    gain_of = (lambda c: float(c[gain_factor])) if gain_factor else (lambda c: 0.5)
    if shape.manual_session:
        rel = write_log(shape, rd, raw, f"{participant}_manual", drive(shape, rd, None, False, 0.0, rng))
        rows.append({"file": rel, "participant": participant, "day": 1, **{f: "" for f in shape.factors},
                     "trial": 1, "training": 0})
    training = shape.training_condition()
    rel = write_log(shape, rd, raw, f"{participant}_training", drive(shape, rd, None, True, gain_of(training), rng))
    rows.append({"file": rel, "participant": participant, "day": shape.haptic_day, **training, "trial": 1, "training": 1})
    for trial in range(1, trials + 1):
        for k, condition in enumerate(shape.conditions()):
            constants = by_run[(participant, *condition.values())] if by_run is not None else None
            rel = write_log(shape, rd, raw, f"{participant}_c{k:02d}_t{trial}", drive(shape, rd, constants, True, gain_of(condition), rng))
            rows.append({"file": rel, "participant": participant, "day": shape.haptic_day, **condition, "trial": trial,
                         "training": 0})
    return rows


def write_experiment(shape: Shape, raw: Path) -> dict:
    """Logs, runs.csv, participants.csv, questionnaires.csv (and the centreline file) of ``shape`` under ``raw``.

    Returns the params the lab writes (sections to update in the ``hsc init`` params.yaml).
    """
    rd = road()
    rng = np.random.default_rng(shape.seed + 1000)
    constants = truth_constants(shape)
    by_run = {key: dict(zip(g["curve"], g["torque_driver_nm"]))
              for key, g in constants.groupby(["participant", *shape.factors], sort=False)}
    rows = []
    for participant, _ in shape.participants:
        rows += participant_runs(shape, participant, raw, rng, by_run)
    pd.DataFrame(rows).to_csv(raw / "runs.csv", index=False)
    people = pd.DataFrame([{"participant": p, "group": g, "age": 20 + i, "gender": "fm"[i % 2]}
                           for i, (p, g) in enumerate(shape.participants)])
    people.to_csv(raw / "participants.csv", index=False)
    questionnaires(shape).to_csv(raw / "questionnaires.csv", index=False)

    params: dict = {
        "design": {"groups": list(shape.groups), "within": shape.within, "roles": shape.roles,
                   "sessions": {"manual": 1 if shape.manual_session else None, "haptic": shape.haptic_day},
                   "training": [shape.training_condition()]},
        "ingest": {"columns": {ch: {"column": col, "unit": unit} for ch, (col, unit) in shape.columns.items()},
                   "sample_rate_hz": RATE_HZ},
        "road": {"directions": DIRECTIONS},
    }
    if shape.friedman_across:
        params["subjective"] = {"friedman_across": shape.friedman_across}
    if shape.world_rotation_deg is not None:
        st = np.append(np.arange(0.0, rd.length_m, 0.5), rd.length_m)
        cx, cy = rd.centre_xy(st)
        a = math.radians(shape.world_rotation_deg)
        wx, wy = cx * math.cos(a) - cy * math.sin(a) + 5000.0, cx * math.sin(a) + cy * math.cos(a) - 1200.0
        _lab_text(pd.DataFrame({"x": wx, "y": wy}), ["m", "m"], raw / "centreline.csv")
        params["road"] = {"centreline_file": "data/raw/centreline.csv"}
        params["ingest"]["columns"].update({"x": {"column": "PosX", "unit": "m"}, "y": {"column": "PosY", "unit": "m"}})
        params["ingest"]["frame"] = {"origin_m": [5000.0, -1200.0], "rotation_deg": -shape.world_rotation_deg, "mirror_y": False}
    return params


def with_participants(shape: Shape, per_group: dict[str, int]) -> Shape:
    """``shape`` with ``per_group[g]`` participants in group ``g`` (ids g1, g2, ...; for benchmarks)."""
    import dataclasses

    return dataclasses.replace(shape, groups={g: [f"{g}{i}" for i in range(1, n + 1)] for g, n in per_group.items()})


def questionnaires(shape: Shape) -> pd.DataFrame:
    """CARS (1-10) and Van der Laan items (-2..2) of every participant x condition: the first
    factor's levels shift the ratings, so the Friedman tests have something to find."""
    rng = np.random.default_rng(shape.seed + 2000)
    rows = []
    across = shape.friedman_factor
    for participant, group in shape.participants:
        for condition in shape.conditions():
            shift = shape.within[across].index(condition[across])
            rows.append({"participant": participant, "group": group, **condition, "cars": int(np.clip(rng.integers(2, 8) + shift, 1, 10)), "confidence": "A",
                         **{f"q{i}": int(np.clip(rng.integers(-2, 2) + (shift > 0), -2, 2)) for i in range(1, 10)}})
    return pd.DataFrame(rows)


def hsc_command() -> list[str]:
    """How the tests call ``hsc``: the wheel installed by ``make test`` (HSC_INSTALLED_PYTHON,
    the copy users get) when there is one, else this checkout's package."""
    import os
    import sys

    installed = os.environ.get("HSC_INSTALLED_PYTHON")
    return [installed, "-m", "pipeline.cli"] if installed else [sys.executable, "-m", "pipeline.cli"]


def hsc(args: list[str], cwd: Path, check: bool = True, timeout: float = 900):
    import os
    import subprocess

    env = {**os.environ, "HSC_PROGRESS": "0", "PYTHONUNBUFFERED": "1"}
    proc = subprocess.run([*hsc_command(), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    if check:
        assert proc.returncode == 0, f"hsc {' '.join(args)}:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc


def make_project(shape: Shape, folder: Path) -> Path:
    """``hsc init`` + the shape's data and params (only params.yaml is edited, as a lab would)."""
    import yaml

    hsc(["init", str(folder)], cwd=folder.parent)
    lab_params = write_experiment(shape, folder / "data/raw")
    params_file = folder / "params.yaml"
    params = yaml.safe_load(params_file.read_text())
    for section, values in lab_params.items():
        if section == "design":
            params[section] = {**params[section], **values}
        else:
            params[section] = {**params.get(section, {}), **values}
    params["sensitivity"] = {**params["sensitivity"], "readings": []}
    params_file.write_text(yaml.safe_dump(params, sort_keys=False, allow_unicode=True))
    return folder
