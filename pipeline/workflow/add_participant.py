"""Adding a participant to an experiment without touching the existing raw data.

A new participant's logs are copied (never moved) into ``data/raw/added/<id>/logs/``, keeping
their paths relative to the logs folder (``day-1/run1.parquet`` and ``day-2/run1.parquet`` stay
two files), with the participant's own ``runs.csv`` and ``participants.csv`` beside
``logs/``, and ``questionnaires.csv`` when the participant brings questionnaire answers
(``--questionnaires FILE``, or a ``questionnaires.csv`` in the logs folder); the ingest stage
reads those manifests beside the main one, and every reader of participants or answers reads
these folders through :mod:`pipeline.subjective.sources`.

The add is all or nothing:

1. before anything is copied, the group must be one of ``design.groups`` and every row of
   runs.csv must name a session of ``design.sessions`` (``day``) and, in the haptic session,
   declared levels of every within factor of ``design.within`` (compared with
   :func:`pipeline.experiment.same_level`, so ``0.50`` is the level ``0.5``); the answers, if
   any, must pass the subjective stage's own validation
   (:func:`pipeline.subjective.questionnaire.read_questionnaires`: factor columns and levels,
   group, item ranges, one row per condition) and be the new participant's, in its group;
2. the logs are copied into a staging folder that no reader scans (``<added_dir>/../.staging/``:
   the ingest reads ``<added_dir>/*/runs.csv`` only) and every run is validated there;
3. only then is the staging folder renamed, in one step, to ``<added_dir>/<id>``.

A failure, an exception or a stop signal (Ctrl-C, SIGTERM: ``hsc`` turns them into exceptions)
removes the staging folder. A process killed outright (SIGKILL, power loss) can leave it behind,
where nothing reads it; the next add of the same id removes it first, so a retry works.

A participant added without answers is in the objective analyses and, in the subjective
ones, a non-respondent of its group.

Re-running the pipeline afterwards (``hsc run`` or ``dvc repro``) processes only the new
participant's runs, because per-run outputs are cached by content, and then recomputes the
group-level tables, figures and report.
"""

from __future__ import annotations

import shutil
import stat
from pathlib import Path, PurePosixPath

import pandas as pd

from pipeline.errors import PipelineError, ResourceError, resource_error

#: Sub-folder of a participant's folder that holds the copied logs (so that no log can clash
#: with the participant's runs.csv / participants.csv).
LOGS = "logs"
#: Folder, beside the added participants' folder, where an add is assembled before it is renamed.
STAGING = ".staging"


def run_columns(design) -> list[str]:
    """The columns a new participant's runs.csv must have, for ``design``."""
    return ["file", "day", *design.factors, "trial", "training"]


def staging_folder(added_dir: str | Path, pid: str) -> Path:
    """Where the add of ``pid`` is assembled: beside ``added_dir``, never inside it."""
    added_dir = Path(added_dir)
    return added_dir.parent / STAGING / f"{added_dir.name}-{pid}"


def existing_participants(main_manifest: Path, added_dir: Path) -> set[str]:
    """Participant ids already in the experiment (main participants.csv and every added one).

    Read by :func:`pipeline.subjective.sources.read_all_participants`, the one reader of the
    experiment's participants.
    """
    from pipeline.subjective.sources import read_all_participants

    main = Path(main_manifest).with_name("participants.csv")
    return set(read_all_participants(main if main.exists() else None, added_dir).index)


def _declared(values) -> str:
    from pipeline.experiment import level_text

    return ", ".join(level_text(v) for v in values)


def check_group(group: str, design) -> str:
    """The declared group ``group`` names (as declared); an error naming the declared groups otherwise."""
    found = design.group(group)
    if found is None:
        raise PipelineError(f"group {group!r} is not one of the design's groups ({_declared(design.groups)})",
                            hint="give --group as declared in params.yaml design.groups (or declare the group there)")
    return found


def _relative_log(name: str, logs: Path, runs_file: Path, row: int) -> str:
    """``name`` as a clean relative POSIX path inside ``logs`` (it must not leave the folder)."""
    if not name:
        raise PipelineError("file is empty", file=runs_file, row=row, column="file", hint=f"give the log's path relative to {logs}")
    path = PurePosixPath(name.replace("\\", "/"))
    if path.is_absolute() or ".." in path.parts:
        raise PipelineError(f"log {name!r} is not inside the logs folder {logs}", file=runs_file, row=row, column="file",
                            hint="give paths relative to --logs, without '..'")
    clean = PurePosixPath(*[p for p in path.parts if p not in ("", ".")])
    if not (logs / clean).is_file():
        raise PipelineError(f"log {name!r} not found in {logs}", file=runs_file, row=row, column="file")
    return str(clean)


def _check_levels(runs: pd.DataFrame, design, runs_file: Path) -> pd.DataFrame:
    """Days and within-factor levels of every row checked against the design (the ingest's rule,
    :func:`pipeline.ingest.manifest.check_condition`); levels written as declared."""
    from pipeline.experiment import level_text
    from pipeline.ingest.manifest import check_condition

    out = runs.copy()
    for i, rec in enumerate(runs.to_dict("records"), start=1):  # one iteration per run
        training = str(rec.get("training", "")).strip().lower() in ("1", "true", "yes", "y")
        try:
            day, levels = check_condition(rec["day"], {f: rec[f] for f in design.factors}, training, design)
        except PipelineError as err:
            raise PipelineError(err.message, file=runs_file, row=i, column=err.column, hint=err.hint) from None
        out.at[i - 1, "day"] = str(day)
        for factor, level in levels.items():
            out.at[i - 1, factor] = level_text(level)
    return out


def _read_new_runs(logs: Path, runs_file: Path, pid: str, design) -> pd.DataFrame:
    need = run_columns(design)
    if not runs_file.exists():
        raise PipelineError("no runs.csv for the new participant's logs", file=runs_file,
                            hint=f"write {runs_file} with columns {', '.join(need)} (file relative to {logs})")
    try:
        runs = pd.read_csv(runs_file, dtype=str, keep_default_na=False, skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise PipelineError(f"cannot read runs.csv: {err}", file=runs_file, hint=f"a CSV with columns {', '.join(need)}") from None
    runs.columns = [c.strip() for c in runs.columns]
    runs = runs.apply(lambda col: col.str.strip())
    missing = [c for c in need if c not in runs.columns]
    if missing:
        raise PipelineError(f"missing column(s) {', '.join(missing)}", file=runs_file, hint=f"columns are {', '.join(need)}")
    if runs.empty:
        raise PipelineError("runs.csv lists no run", file=runs_file, hint="one row per run of the new participant")
    if "participant" in runs.columns:
        other = runs.loc[runs["participant"] != pid, "participant"]
        if len(other):
            row = int(other.index[0]) + 1
            raise PipelineError(f"participant {other.iloc[0]!r} differs from --id {pid}", file=runs_file, row=row, column="participant",
                                hint="one folder of logs per participant")
    runs["participant"] = pid
    runs["file"] = [_relative_log(name, logs, runs_file, i) for i, name in enumerate(runs["file"], start=1)]
    dup = runs["file"].duplicated(keep=False)
    if dup.any():
        rows = [int(i) + 1 for i in runs.index[dup]]
        raise PipelineError(f"rows {rows} name the same log {runs['file'][dup].iloc[0]!r}", file=runs_file, row=rows[0], column="file",
                            hint="each run is its own log file")
    runs = _check_levels(runs, design, runs_file)
    order = ["file", "participant", *[c for c in need if c != "file"]]
    return runs[[*order, *[c for c in runs.columns if c not in order]]]


def answers_file(logs: Path, questionnaires) -> Path | None:
    """The answer file of an add: ``questionnaires`` when given, else ``logs/questionnaires.csv`` when it exists.

    ``questionnaires=False`` means none (an experiment without questionnaires).
    """
    from pipeline.subjective.sources import QUESTIONNAIRES

    if questionnaires is False:
        return None
    if questionnaires is not None:
        return Path(questionnaires)
    default = Path(logs) / QUESTIONNAIRES
    return default if default.is_file() else None


def _check_answers(path: Path, pid: str, group: str, design, main_questionnaires) -> pd.DataFrame:
    """The new participant's answers, validated as the subjective stage validates a questionnaire file.

    Every row must be the new participant's (``--id``) in its group (``--group``), and the
    experiment's own questionnaire file must not already hold answers of that id (the stage
    would refuse two sets of answers of one participant).
    """
    from pipeline.subjective.questionnaire import _check_participants, _read_raw, read_questionnaires
    from pipeline.subjective.sources import id_key

    if not path.is_file():
        raise PipelineError("questionnaire file not found", file=path,
                            hint="give the new participant's answers with --questionnaires FILE (columns as data/raw/questionnaires.csv)")
    # another participant's row first: it would otherwise show as that participant's missing conditions
    raw = _read_raw(path, design)
    other = raw[(raw["participant"] != "") & (raw["participant"].map(id_key) != id_key(pid))]  # empty: the reader's error
    if len(other):
        raise PipelineError(f"participant {other['participant'].iloc[0]!r} differs from --id {pid}", file=path,
                            row=int(other.index[0]), column="participant",
                            hint="the answer file of an add holds the new participant's rows only")
    table = read_questionnaires(path, design)
    _check_participants(table, path, pd.Series({pid: group}))
    if main_questionnaires is not None and Path(main_questionnaires).is_file():
        try:
            ids = pd.read_csv(main_questionnaires, dtype=str, usecols=["participant"], keep_default_na=False,
                              encoding="utf-8-sig")["participant"]
        except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
            ids = pd.Series([], dtype=str)  # an unreadable main file is the subjective stage's error to report
        if (ids.map(id_key) == id_key(pid)).any():
            raise PipelineError(f"participant {pid} already has answers in {main_questionnaires}", file=path,
                                hint="remove those rows from the experiment's questionnaire file, or add the participant without answers")
    return table


def _remove(folder: Path) -> None:
    if folder.exists():
        shutil.rmtree(folder)


#: Longest participant id: it is part of the participant's folder and every run's file name.
MAX_ID_LENGTH = 64


def add_participant(pid: str, group: str, logs: str | Path, *, main_manifest: str | Path, added_dir: str | Path,
                    ingest_cfg, road_cfg, info: dict[str, str] | None = None, runs_file: str | Path | None = None,
                    design=None, questionnaires: str | Path | None | bool = None,
                    main_questionnaires: str | Path | None = None) -> Path:
    """Validate and add one participant's logs and answers; returns the participant's folder.

    Parameters
    ----------
    pid, group : the new participant's id and group (one of ``design.groups``).
    logs : the folder of the participant's logs (with its runs.csv unless ``runs_file``).
    main_manifest, added_dir : the experiment's runs.csv and the folder of added participants.
    ingest_cfg, road_cfg : the ``ingest`` and ``road`` sections (every run is validated).
    info : further participants.csv columns (age, gender, ...).
    runs_file : the participant's runs.csv when it is not in ``logs``.
    design : the ``design`` section (default: the default design; pass ``params.design``).
    questionnaires : the participant's answer file (the questionnaire file's columns, its
        rows only); None = ``logs/questionnaires.csv`` when it exists; False = no answers.
    main_questionnaires : the experiment's questionnaire file (``experiment.questionnaires``),
        which must not hold answers of ``pid`` already when answers are added.

    Raises
    ------
    PipelineError
        (and adds nothing, logs included) when the id exists, the group or a level is not in
        ``design``, a log is missing, the answers are invalid or not the participant's, or any
        run fails validation; the message lists every failing run.
    ResourceError
        A full disk or an unwritable folder; adds nothing either.
    """
    from pipeline.experiment import DesignConfig
    from pipeline.ingest.canonical import ingest_run
    from pipeline.ingest.manifest import read_manifest
    from pipeline.road.geometry import road_from_config

    design = design if design is not None else DesignConfig()
    pid = str(pid).strip()
    if not pid or pid.startswith(".") or any(c in pid for c in "/\\ ,"):
        raise PipelineError(f"participant id {pid!r} must be non-empty without spaces, commas or slashes, not starting with '.'")
    if len(pid) > MAX_ID_LENGTH:
        # the id names the participant's folder and every run file: a file system's name limit
        # (255 bytes) would make every later run fail, so it is refused before anything is written
        raise PipelineError(f"participant id of {len(pid)} characters: at most {MAX_ID_LENGTH}",
                            hint="give a shorter id (it is part of every run's file name)")
    group = check_group(group, design)
    clash = {k: v for k, v in (info or {}).items() if k in ("participant", "group")}
    if "participant" in clash and str(clash["participant"]).strip() != pid:
        raise PipelineError(f"--info participant={clash['participant']} contradicts --id {pid}",
                            hint="give the id once, with --id")
    if "group" in clash and str(clash["group"]).strip() != group:
        raise PipelineError(f"--info group={clash['group']} contradicts --group {group}",
                            hint="give the group once, with --group (as declared in design.groups)")
    info = {k: v for k, v in (info or {}).items() if k not in ("participant", "group")}
    logs = Path(logs)
    added_dir = Path(added_dir)
    main_manifest = Path(main_manifest)
    if pid in existing_participants(main_manifest, added_dir):
        raise PipelineError(f"participant {pid} already exists", hint="choose a new id, or edit the manifest to change an existing participant")
    target = added_dir / pid
    if target.exists():
        raise PipelineError(f"folder {target} exists but holds no participants.csv", file=target,
                            hint="remove or rename the folder, then add the participant again")
    user_runs = Path(runs_file) if runs_file else logs / "runs.csv"
    runs = _read_new_runs(logs, user_runs, pid, design)
    answers = answers_file(logs, questionnaires)
    if answers is not None:  # checked before anything is copied: a bad answer file adds nothing
        _check_answers(answers, pid, group, design, main_questionnaires)

    staging = staging_folder(added_dir, pid)
    _remove(staging)  # left by an add that was killed outright: a retry starts afresh
    _remove(added_dir / f".staging-{pid}")  # the same, from versions that staged inside added_dir
    try:
        try:
            for name in runs["file"]:
                dest = staging / LOGS / name
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(logs / name, dest)
                dest.chmod(dest.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))  # raw data are read-only
            written = runs.assign(file=[f"{LOGS}/{n}" for n in runs["file"]])
            written.to_csv(staging / "runs.csv", index=False)
            pd.DataFrame([{"participant": pid, "group": group, **(info or {})}]).to_csv(staging / "participants.csv", index=False)
            if answers is not None:
                from pipeline.subjective.sources import QUESTIONNAIRES

                # the file as the lab wrote it (validated above), read-only like the logs
                dest = staging / QUESTIONNAIRES
                shutil.copy2(answers, dest)
                dest.chmod(dest.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
        except OSError as err:
            found = resource_error(err, getattr(err, "filename", None) or staging)
            if found is None:
                raise
            raise found from err

        road = road_from_config(road_cfg, ingest_cfg.frame)
        failures = []
        for run in read_manifest(staging / "runs.csv", design=design):
            source = logs / runs["file"].iloc[run.row - 1]
            if run.error is not None:
                e = run.error
                failures.append(str(PipelineError(e.message, file=user_runs, row=e.row, column=e.column, hint=e.hint)))
                continue
            try:
                ingest_run(run.path, run.meta, ingest_cfg, road)
            except ResourceError:
                raise
            except PipelineError as e:
                failures.append(str(PipelineError(e.message, file=source, row=e.row, column=e.column, hint=e.hint)))
        if failures:
            raise PipelineError(f"participant {pid} not added: {len(failures)} run(s) failed validation:\n  " + "\n  ".join(failures),
                                hint="fix the logs or runs.csv and run add-participant again")
        target.parent.mkdir(parents=True, exist_ok=True)
        staging.rename(target)  # one step: the participant is there completely or not at all
    finally:
        _remove(staging)
        try:
            staging.parent.rmdir()  # only when empty (another add may be under way)
        except OSError:
            pass
    return target
