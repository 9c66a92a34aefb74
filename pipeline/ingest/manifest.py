"""The run manifest (runs.csv) and the participant table (participants.csv).

runs.csv: one row per run, columns ``file, participant, day``, one column per within factor of
``design.within`` (in the demo ``hcr, ff``), ``trial, training`` and optionally ``synthetic`` and
``order`` (the run's position in the session as actually run; any further column is kept in the
run metadata under ``extra``, like those of participants.csv); ``file`` is relative to runs.csv;
the factor columns are empty for a manual-session run. participants.csv: ``participant, group``
and any other columns (kept in the run metadata under ``extra``).

A problem with the whole file (missing, unreadable, a missing column) raises. A problem with
one row (its log missing, a duplicated run, an unknown participant, a bad day / level / trial /
training value) is returned with that row, so that the other runs can still be ingested.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import re

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.schema import RunMeta

PARTICIPANT_COLUMNS = ["participant", "group"]


def run_columns(factors) -> list[str]:
    """The columns runs.csv must have: ``file, participant, day``, the within ``factors``, ``trial, training``."""
    return ["file", "participant", "day", *factors, "trial", "training"]


_TRUE = {"1", "true", "yes", "y"}
_FALSE = {"", "0", "false", "no", "n"}
#: what a participant id or a level name that becomes part of a file name may be made of
SAFE_NAME = re.compile(r"^[A-Za-z0-9._-]+$")


def check_safe_name(value: str, column: str) -> None:
    """A value that ends up in a file name (run id): only ``[A-Za-z0-9._-]``, not ``.`` or ``..``,
    so that no output lands outside the output folder and no two runs share a file."""
    if not SAFE_NAME.match(value) or value in (".", ".."):
        raise PipelineError(f"{column} {value!r} cannot be part of a file name", column=column,
                            hint="use only letters, digits, '.', '_' and '-' (not '.' or '..' alone)")


@dataclass
class ManifestRun:
    """One row of runs.csv: its metadata, or the error that stops it being ingested."""

    row: int  # 1-based data row of runs.csv
    file_text: str  # as written in runs.csv
    path: Path  # resolved against runs.csv's folder
    meta: RunMeta | None
    error: PipelineError | None = None


def _read_table(path: Path, need: list[str], what: str) -> pd.DataFrame:
    if not path.is_file():
        raise PipelineError(f"{what} not found", file=path, hint=f"give the path of {what} (columns {', '.join(need)})")
    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise PipelineError(f"cannot read {what}: {err}", file=path, hint=f"{what} is a CSV with columns {', '.join(need)}") from None
    table.columns = [c.strip() for c in table.columns]
    missing = [c for c in need if c not in table.columns]
    if missing:
        raise PipelineError(f"missing column(s) {', '.join(missing)}", file=path, hint=f"{what} needs columns {', '.join(need)}")
    return table.apply(lambda col: col.str.strip())


def read_participants(path: str | Path) -> pd.DataFrame:
    """participants.csv indexed by participant (as text); duplicated participants are an error."""
    path = Path(path)
    table = _read_table(path, PARTICIPANT_COLUMNS, "participants.csv")
    dup = table["participant"].duplicated(keep=False)
    if dup.any():
        rows = [int(i) + 1 for i in table.index[dup]]
        raise PipelineError(f"participant {table['participant'][dup].iloc[0]!r} listed more than once (rows {rows})",
                            file=path, row=rows[0], column="participant", hint="one row per participant")
    return table.set_index("participant")


def _row_meta(rec: dict[str, str], participants: dict[str, dict[str, str]], synthetic_default: bool,
              factors: list[str]) -> RunMeta:
    """RunMeta of a manifest row; raises PipelineError(column=...) for a bad value. ``participants``:
    participants.csv as participant -> its row (``read_participants(...).to_dict("index")``);
    ``factors``: the design's within factors (the row's levels are checked against the design
    afterwards, :func:`check_against_design`)."""
    participant = rec["participant"]
    if not participant:
        raise PipelineError("participant is empty", column="participant", hint="give the participant id")
    check_safe_name(participant, "participant")
    if participant not in participants:
        raise PipelineError(f"participant {participant!r} is not in participants.csv", column="participant",
                            hint="add the participant (with its group) to participants.csv or fix the id")
    try:
        day = int(rec["day"])
    except ValueError:
        raise PipelineError(f"day {rec['day']!r} is not a session number", column="day",
                            hint="the session's number, as in params.yaml design.sessions (thesis: 1 = manual, 2 = haptic)") from None
    condition = {factor: rec[factor] or None for factor in factors}
    for factor, value in condition.items():
        if value is not None:
            check_safe_name(value, factor)
    try:
        trial = int(rec["trial"])
    except ValueError:
        trial = 0
    if trial < 1:
        raise PipelineError(f"trial {rec['trial']!r} is not a positive integer", column="trial", hint="number trials 1, 2, ...")
    training_text = rec["training"].lower()
    if training_text not in _TRUE | _FALSE:
        raise PipelineError(f"training {rec['training']!r} is not true/false", column="training", hint="use 0/1 or true/false")
    synthetic_text = rec.get("synthetic", "").lower()
    if synthetic_text not in _TRUE | _FALSE:
        raise PipelineError(f"synthetic {rec['synthetic']!r} is not true/false", column="synthetic", hint="use 0/1 or true/false")
    person = participants[participant]
    extra = {k: v for k, v in person.items() if k != "group" and v != ""}
    # further runs.csv columns describe the run (e.g. `order`, its position in the session as run)
    ignored = {*run_columns(factors), "synthetic", "group"}
    extra.update({k: v for k, v in rec.items() if k not in ignored and v != ""})
    return RunMeta(
        participant=participant, day=day, trial=trial, condition=condition,
        training=training_text in _TRUE,
        synthetic=synthetic_text in _TRUE if synthetic_text else synthetic_default,
        group=person["group"] or None, extra=extra,
    )


def _blank(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value)) or (isinstance(value, str) and not value.strip())


def check_condition(day, levels: dict, training: bool, design) -> tuple[int, dict]:
    """The run's session ``day`` and its within-factor ``levels`` as ``design`` declares them.

    ``day`` must be one of ``design.sessions``; a manual-session run has no condition; a
    measured haptic-session run has a declared level of every within factor (compared
    numerically where both parse as numbers); a training run may be a manual warm-up, and its
    levels may lie outside the design. Raises :class:`PipelineError` naming the column. One
    rule for the ingest (:func:`check_against_design`) and ``hsc add-participant``.
    """
    from pipeline.experiment import level_text, same_level

    sessions = design.sessions
    days = {d: name for name, d in (("manual", sessions.manual), ("haptic", sessions.haptic)) if d is not None}
    day_value = next((d for d in days if same_level(d, day)), None)
    if day_value is None:
        raise PipelineError(f"day {str(day)!r} is not a session of the design (declared: "
                            + ", ".join(f"{name} = day {d}" for d, name in days.items()) + ")",
                            column="day", hint="use the day values of params.yaml design.sessions")
    given = {factor: value for factor, value in levels.items() if not _blank(value)}
    if days[day_value] == "manual":
        if given:
            factor, value = next(iter(given.items()))
            raise PipelineError(f"{factor} {level_text(value)!r} on the manual session (day {day_value}): manual runs have no {factor}",
                                column=factor, hint=f"clear {factor} or set day to the haptic session ({sessions.haptic})")
        return day_value, {}
    if not given and training:
        return day_value, {}
    declared = {}
    for factor in design.within:
        value = levels.get(factor)
        level = None if _blank(value) else design.level(factor, value)
        if level is None and not (training and not _blank(value)):
            raise PipelineError(f"{factor} {'' if _blank(value) else level_text(value)!r} is not a level of {factor} "
                                f"(declared: {', '.join(level_text(v) for v in design.within[factor])})", column=factor,
                                hint=f"write one of the levels of params.yaml design.within.{factor}")
        declared[factor] = value if level is None else level
    return day_value, declared


def check_against_design(meta: RunMeta, design) -> RunMeta:
    """``meta`` with its levels spelt as ``design`` declares them (:func:`check_condition`); the group of a
    participant with haptic-session runs must be one of ``design.groups``."""
    _, levels = check_condition(meta.day, meta.condition, meta.training, design)
    group = design.group(meta.group) if meta.group is not None else None
    # the design's groups are those of the haptic session's analyses; a driver of the manual
    # session only (e.g. one not invited back) need not belong to one
    if group is None and meta.haptic:
        raise PipelineError(f"group {meta.group!r} of participant {meta.participant} is not a group of the design "
                            f"(design.groups: {', '.join(design.groups)})", column="group",
                            hint="fix the group in participants.csv (a typo makes a new ANOVA group) or declare it in design.groups")
    values = {"group": group} if group is not None else {}
    condition = {factor: levels.get(factor) for factor in design.factors}
    return dataclasses.replace(meta, condition=condition, **values)


def read_manifest(runs_csv: str | Path, participants_csv: str | Path | None = None, design=None) -> list[ManifestRun]:
    """Every row of runs.csv with its metadata or its error (see the module docstring).

    Each row is checked against ``design`` (params.design; the default design when None,
    :func:`check_against_design`)."""
    from pipeline.experiment import DesignConfig

    design = design if design is not None else DesignConfig()
    runs_csv = Path(runs_csv)
    table = _read_table(runs_csv, run_columns(design.factors), "runs.csv")
    participants = read_participants(participants_csv if participants_csv is not None else runs_csv.parent / "participants.csv")
    people = participants.to_dict("index")  # one lookup per run: DataFrame.loc costs ~0.2 ms a row
    base = runs_csv.parent
    runs: list[ManifestRun] = []
    for i, rec in enumerate(table.to_dict("records"), start=1):  # one iteration per run, not per sample
        path = base / rec["file"]
        try:
            if not rec["file"]:
                raise PipelineError("file is empty", column="file", hint="give the log's path relative to runs.csv")
            meta = _row_meta(rec, people, synthetic_default=False, factors=design.factors)
            meta = dataclasses.replace(meta, source_file=rec["file"])
            meta = check_against_design(meta, design)
            if not path.is_file():
                raise PipelineError(f"log file {rec['file']!r} not found (looked for {path})", column="file",
                                    hint="fix the path (relative to runs.csv) or remove the row")
            runs.append(ManifestRun(i, rec["file"], path, meta))
        except PipelineError as err:
            runs.append(ManifestRun(i, rec["file"], path, None, PipelineError(
                err.message, file=runs_csv, row=i, column=err.column, hint=err.hint)))
    # duplicated runs: every copy fails, since which one is right cannot be known
    ids = pd.Series([r.meta.run_id if r.meta else None for r in runs])
    dup = ids.notna() & ids.duplicated(keep=False)
    for k in map(int, dup.to_numpy().nonzero()[0]):
        other = [runs[j].row for j in map(int, (ids == ids[k]).to_numpy().nonzero()[0]) if j != k]
        m = runs[k].meta
        runs[k].error = PipelineError(
            f"duplicated run (participant {m.participant}, day {m.day}, condition {m.condition_text}, trial {m.trial}, "
            f"training {m.training}) also in row(s) {other}",
            file=runs_csv, row=runs[k].row, hint="give each repetition its own trial number, or remove the extra row",
        )
        runs[k].meta = None
    mark_shared_files(runs, str(runs_csv))
    return runs


def mark_shared_files(runs: list[ManifestRun], where: str) -> None:
    """A log file listed for two runs (e.g. under two trials) fails in every row: which run it
    is cannot be known. Rows that already failed for another reason are not counted."""
    by_file: dict[Path, list[ManifestRun]] = {}
    for r in runs:
        if r.meta is not None and r.error is None:
            by_file.setdefault(r.path.resolve(), []).append(r)
    for rows in by_file.values():
        if len(rows) > 1:
            for r in rows:
                others = [f"{o.meta.run_id}" for o in rows if o is not r]
                r.error = PipelineError(f"log file {r.file_text!r} is also listed as run(s) {others} ({where})",
                                        file=where, row=r.row, column="file",
                                        hint="each log is one run: fix the file name of the wrong row")
