"""The one reader of an experiment's participants and questionnaire answers, added participants included.

An experiment's participants are listed in ``participants.csv`` beside the manifest and in
``<added>/<id>/participants.csv`` for each participant added with ``hsc add-participant``
(``data/raw/added`` in a project, :data:`pipeline.workflow.paths.ADDED`); their answers are in
``experiment.questionnaires`` and in ``<added>/<id>/questionnaires.csv`` when the participant
was added with answers. Every stage that needs the participants or the answers reads them here,
so that a participant added with ``hsc add-participant`` is in all of them or in none.

Folders whose name starts with ``.`` are never read: ``hsc add-participant`` assembles an add in
such a folder (its staging) before one rename makes it visible.

Functions
---------
* :func:`added_folders`, :func:`participant_files`, :func:`questionnaire_files`: which files.
* :func:`read_all_participants`: the participants of all files, one table.
* :func:`read_all_questionnaires`: the validated answers of all files, one table.
* :func:`respondents`: per group, participants with and without answers.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.subjective.questionnaire import id_key

#: The answer file of an added participant, in its folder (and the default one in ``--logs``).
QUESTIONNAIRES = "questionnaires.csv"
#: The participant file beside a manifest and in an added participant's folder.
PARTICIPANTS = "participants.csv"


def added_folders(added_dir: str | Path | None) -> list[Path]:
    """The folders of the added participants under ``added_dir``, sorted by name (none when it is absent or None)."""
    if added_dir is None:
        return []
    added_dir = Path(added_dir)
    if not added_dir.is_dir():
        return []
    # a dot-folder is an add still being assembled (or the leftover of a killed one): not a participant
    return sorted(p for p in added_dir.iterdir() if p.is_dir() and not p.name.startswith("."))


def participant_files(main: str | Path | None, added_dir: str | Path | None) -> list[Path]:
    """``main`` (a participants.csv, or None to leave it out) and each added participant's participants.csv that exists."""
    files = [Path(main)] if main is not None else []
    return files + [d / PARTICIPANTS for d in added_folders(added_dir) if (d / PARTICIPANTS).is_file()]


def questionnaire_files(main: str | Path | None, added_dir: str | Path | None) -> list[Path]:
    """``main`` (the experiment's questionnaire file, or None) and each added participant's questionnaires.csv that exists."""
    files = [Path(main)] if main is not None else []
    return files + [d / QUESTIONNAIRES for d in added_folders(added_dir) if (d / QUESTIONNAIRES).is_file()]


def read_all_participants(main: str | Path | None, added_dir: str | Path | None) -> pd.DataFrame:
    """The participants of ``main`` and of every added participant, one table.

    Parameters
    ----------
    main : participants.csv beside the manifest, or None (e.g. the demo's synthetic
        participants, who are not the questionnaires' respondents).
    added_dir : the folder of the added participants (``data/raw/added``), or None.

    Returns
    -------
    DataFrame
        Indexed by participant (text, as written), columns ``group`` and every other column
        of the files (empty where a file lacks it), plus ``source`` (the file of the row).
        Files in :func:`participant_files` order.

    Raises
    ------
    PipelineError
        A file cannot be read (:func:`pipeline.ingest.manifest.read_participants`), or a
        participant is listed in two files (naming both).
    """
    from pipeline.ingest.manifest import read_participants

    frames = []
    seen: dict[str, Path] = {}
    for path in participant_files(main, added_dir):
        table = read_participants(path)
        for participant in table.index:
            key = id_key(participant)
            if key in seen:
                raise PipelineError(f"participant {participant!r} is listed in {seen[key]} and in {path}", file=path,
                                    column="participant", hint="one participant, one row: remove one of the two")
            seen[key] = path
        frames.append(table.assign(source=str(path)))
    if not frames:
        return pd.DataFrame(columns=["group", "source"], index=pd.Index([], name="participant", dtype=object))
    return pd.concat(frames).fillna("")


def participant_groups(participants: pd.DataFrame, design) -> pd.Series:
    """participant (text) -> declared group (None = no group), checked against the design.

    ``participants`` as :func:`read_all_participants` returns it. A non-empty group that
    ``design.groups`` does not declare is an error naming the file and its row.
    """
    from pipeline.subjective.questionnaire import check_participant_groups

    parts = []
    for source, rows in participants.groupby("source", sort=False):
        parts.append(check_participant_groups(rows["group"], Path(source), design))
    return pd.concat(parts) if parts else pd.Series([], dtype=object, name="group")


def read_all_questionnaires(main: str | Path, design, added_dir: str | Path | None,
                            groups: pd.Series | None = None) -> pd.DataFrame:
    """The validated answers of ``main`` and of every added participant, one table.

    Each file is read and validated on its own by
    :func:`~pipeline.subjective.questionnaire.read_questionnaires` (columns, groups, levels,
    item ranges, one row per condition; errors name that file and its row), then the tables
    are joined.

    Parameters
    ----------
    main : the experiment's questionnaire file (``experiment.questionnaires``). It may hold a
        header only when an added participant brings answers (a project whose every
        respondent was added).
    design : the ``design`` section.
    added_dir : the folder of the added participants, or None.
    groups : participant -> group (:func:`participant_groups`) to check every participant of
        ``main`` against, or None to leave ``main`` unchecked (the demo: its synthetic
        participants are not the questionnaires' respondents). An added participant's answers
        are always checked against the participants (those of ``groups`` and the added ones).

    Returns
    -------
    DataFrame
        As :func:`~pipeline.subjective.questionnaire.read_questionnaires` returns it, rows of
        ``main`` first, plus ``source`` (the file of the row); ``participant`` is an integer
        when every id is a number, else text.

    Raises
    ------
    PipelineError
        A file is invalid, or a participant has answers in two files (naming both).
    """
    from pipeline.subjective.questionnaire import read_questionnaires

    files = questionnaire_files(main, added_dir)
    added = read_all_participants(None, added_dir)
    added_groups = participant_groups(added, design)
    known = added_groups if groups is None else pd.concat([groups, added_groups[~added_groups.index.isin(groups.index)]])
    tables = []
    for k, path in enumerate(files):
        checked = groups if k == 0 else known
        tables.append(read_questionnaires(path, design, checked, allow_empty=k == 0 and len(files) > 1).assign(source=str(path)))
    seen: dict[str, str] = {}
    for table in tables:
        for participant in pd.unique(table["participant"]):
            key = id_key(participant)
            here = table["source"].iloc[0]
            if key in seen:
                raise PipelineError(f"participant {participant} has answers in {seen[key]} and in {here}", file=here,
                                    column="participant", hint="keep one set of answers per participant: remove the other")
            seen[key] = here
    table = pd.concat(tables, ignore_index=True)
    if len(tables) > 1:
        # joined ids are integers only when every file's are (as one file's would be)
        ids = table["participant"].astype(str)
        table["participant"] = ids.astype(int) if ids.str.fullmatch(r"\d+").all() else ids
        table["group"] = pd.Categorical(table["group"].astype(object), categories=list(design.groups), ordered=True)
    if table.empty:
        read_questionnaires(main, design, groups)  # raises the main file's own error (no data rows)
    return table


def respondents(table: pd.DataFrame, groups: pd.Series | None, design) -> pd.DataFrame:
    """Per design group: its participants, those with answers, and those without (non-respondents).

    Parameters
    ----------
    table : the answers (:func:`read_all_questionnaires`).
    groups : participant -> group of every participant of the experiment (:func:`participant_groups`),
        or None: then the participants are those with answers.
    design : the ``design`` section.

    Returns
    -------
    DataFrame
        Columns ``group, participants, respondents, non_respondents`` (the last: the ids of
        the participants without answers, ``;``-separated, in file order).
    """
    answered = {id_key(p): str(g) for p, g in zip(table["participant"], table["group"].astype(object))}
    everyone = dict(answered)
    if groups is not None:
        for participant, group in groups.items():
            everyone.setdefault(id_key(participant), group)
    rows = []
    for group in design.groups:
        members = [p for p, g in everyone.items() if g == group]
        missing = [p for p in members if p not in answered]
        rows.append({"group": group, "participants": len(members), "respondents": len(members) - len(missing),
                     "non_respondents": ";".join(missing)})
    return pd.DataFrame(rows, columns=["group", "participants", "respondents", "non_respondents"])


def expected_per_group(table: pd.DataFrame, groups: pd.Series | None, design) -> dict[str, int]:
    """How many participants each group has: respondents plus non-respondents (:func:`respondents`)."""
    counts = respondents(table, groups, design).set_index("group")["participants"]
    return {g: int(counts[g]) for g in design.groups}
