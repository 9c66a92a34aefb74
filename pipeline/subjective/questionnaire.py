"""Reading, validating and scoring the questionnaire table.

The table is long format, one row per participant and condition of the design's within
factors (``design.within``, e.g. hcr x ff), with the CARS rating, its confidence letter and the
nine Van der Laan items (see data/raw/README.md). The within factors are columns named after
the factors; ``group`` holds one of ``design.groups`` (it may be left out when the design has a
single group); ``manual_class`` (the day-1 class label) is optional.

An empty answer cell means the answer is unknown; it stays missing (NaN) and is never imputed.
Everything else that is wrong, including a group or level that the design does not declare,
is a :class:`~pipeline.errors.PipelineError` naming the file, the 1-based data row (header
excluded; the file line is row + 1) and the column.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.experiment import level_text, same_level

ITEM_COLUMNS = tuple(f"q{i}" for i in range(1, 10))
ANSWER_COLUMNS = ("cars", "confidence", *ITEM_COLUMNS)
#: Optional column: the participant's day-1 class label (kept in the scores table).
MANUAL_CLASS = "manual_class"
#: The label of "all groups together" in the tables; no design group may be called so.
ALL_GROUPS = "all"

CARS_RANGE = (1, 10)
ITEM_RANGE = (-2, 2)
CONFIDENCE_LETTERS = ("A", "B", "C")
_MANUAL_CLASS = re.compile(r"^R\d+L\d+$")
_HINT_MISSING = "leave a cell empty when the answer is unknown"


def required_columns(design) -> tuple[str, ...]:
    """The columns every questionnaire file of ``design`` needs (``group`` only with 2+ groups)."""
    group = ("group",) if len(design.groups) > 1 else ()
    return ("participant", *group, *design.factors, *ANSWER_COLUMNS)


def _optional_columns(design) -> tuple[str, ...]:
    return (MANUAL_CLASS,) + (("group",) if len(design.groups) == 1 else ())


class _Problems:
    """First problem found (in file order) plus a count of the others, raised together."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.found: list[tuple[int, str, str]] = []

    def add(self, row: int, column: str, message: str) -> None:
        self.found.append((row, column, message))

    def raise_first(self, hint: str | None = None) -> None:
        if not self.found:
            return
        row, column, message = min(self.found, key=lambda f: f[0])
        others = len(self.found) - 1
        more = f"{others} further problem(s) of this kind in the file" if others else None
        hint_text = "; ".join(h for h in (hint, more) if h) or None
        raise PipelineError(f"{message} (file line {row + 1})", file=self.path, row=row, column=column, hint=hint_text)


def _read_raw(path: Path, design, allow_empty: bool = False) -> pd.DataFrame:
    if not path.exists():
        raise PipelineError("questionnaire file not found", file=path, hint="pass the file with --data or set experiment.questionnaires")
    try:
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, na_filter=False, skip_blank_lines=False, encoding="utf-8-sig")
    except pd.errors.EmptyDataError:
        raise PipelineError("the file is empty", file=path) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        raise PipelineError(f"not a readable CSV table: {err}", file=path, hint="save it as UTF-8 CSV with a header row") from None
    raw.columns = [str(c).strip() for c in raw.columns]
    required = required_columns(design)
    missing = [c for c in required if c not in raw.columns]
    if missing:
        factors = [c for c in missing if c in design.factors]
        hint = f"the header must hold: {', '.join(required)}"
        if factors:
            hint += f" (within factors {', '.join(design.factors)} of design.within in params.yaml)"
        raise PipelineError(f"missing column(s) {', '.join(missing)}", file=path, column=missing[0], hint=hint)
    allowed = (*required, *_optional_columns(design))
    unknown = [c for c in raw.columns if c not in allowed]
    if unknown:
        raise PipelineError(
            f"unknown column(s) {', '.join(unknown)}",
            file=path,
            column=unknown[0],
            hint=f"expected: {', '.join(required)}, optionally {', '.join(_optional_columns(design))} (misspelt?)",
        )
    raw = raw[[c for c in allowed if c in raw.columns]].apply(lambda col: col.str.strip())
    # 1-based data row numbers of the file, kept through dropping blank lines.
    raw.index = pd.RangeIndex(1, len(raw) + 1, name="row")
    raw = raw[(raw != "").any(axis=1)]
    if raw.empty and not allow_empty:
        raise PipelineError("the file has a header but no data rows", file=path)
    return raw


def _integer_cells(raw: pd.DataFrame, column: str, low: int, high: int, problems: _Problems) -> pd.Series:
    text = raw[column]
    empty = text == ""
    values = pd.to_numeric(text.where(~empty), errors="coerce")
    for row in raw.index[~empty & values.isna()]:
        problems.add(row, column, f"{column} = {text[row]!r} is not a number")
    bad = values.notna() & ((values % 1 != 0) | (values < low) | (values > high))
    for row in raw.index[bad]:
        problems.add(row, column, f"{column} = {text[row]!r} is out of range: must be an integer from {low} to {high}")
    return values.astype(float)


def _declared_cells(raw: pd.DataFrame, column: str, declared: list, what: str, problems: _Problems) -> pd.Series:
    """The declared value each cell of ``column`` names (:func:`same_level`); others are problems."""
    lookup = {}
    for text in pd.unique(raw[column]):
        lookup[text] = next((d for d in declared if same_level(d, text)), None)
    values = raw[column].map(lookup)
    listed = ", ".join(level_text(d) for d in declared)
    for row in raw.index[values.isna()]:
        text = raw.at[row, column]
        problem = f"{column} is empty" if text == "" else f"unknown {column} {text!r}"
        problems.add(row, column, f"{problem}: the design declares {listed} ({what} in params.yaml)")
    return values


def read_questionnaires(path: str | Path, design, participants: pd.Series | None = None,
                        allow_empty: bool = False) -> pd.DataFrame:
    """Read and validate the questionnaire CSV against the design.

    Parameters
    ----------
    path : the CSV file (columns participant, group, the within factors of ``design``, cars,
        confidence, q1 .. q9; optionally manual_class; group may be left out with one group).
    design : the ``design`` section (:class:`~pipeline.experiment.DesignConfig`): the groups
        and the within factors with their levels.
    participants : participants.csv as read by :func:`read_participant_groups` (participant
        -> group), or None. When given, every participant of the file must be in it, in the
        same group.
    allow_empty : whether a file with a header and no data rows is valid (an empty table):
        the experiment's own file when every respondent was added with ``hsc add-participant``
        (:func:`pipeline.subjective.sources.read_all_questionnaires`).

    Returns
    -------
    DataFrame, one row per participant and condition, in file order, with ``group`` an
    ordered categorical of ``design.groups``, each factor column holding the declared level
    (a cell ``0.50`` becomes the declared ``0.5``), ``cars`` and the items as float (NaN =
    unknown), ``confidence`` as a string (NA = unknown) and ``row``, the data row of the file.

    Raises
    ------
    PipelineError naming file, row and column for: a missing or unknown column; an answer out of
    range (cars 1..10, items -2..2, integers; confidence A/B/C); a non-numeric cell; a group or
    level the design does not declare (the message lists the declared ones); an empty
    identifying cell; a participant whose group or manual class changes between rows, or who
    is not in participants.csv or in another group there; duplicated participant x condition
    rows; a participant without a row for every condition. Empty answer cells are allowed
    (missing).
    """
    path = Path(path)
    _check_group_names(design)
    raw = _read_raw(path, design, allow_empty)
    problems = _Problems(path)

    for row in raw.index[raw["participant"] == ""]:
        problems.add(row, "participant", "participant is empty; it identifies the row and cannot be missing")
    if "group" in raw.columns:
        groups = _declared_cells(raw, "group", list(design.groups), "design.groups", problems)
    else:
        groups = pd.Series(design.groups[0], index=raw.index)
    levels = {f: _declared_cells(raw, f, list(design.within[f]), f"design.within.{f}", problems) for f in design.factors}
    if MANUAL_CLASS in raw.columns:
        for row in raw.index[~raw[MANUAL_CLASS].str.match(_MANUAL_CLASS)]:
            problems.add(row, MANUAL_CLASS, f"manual_class {raw.at[row, MANUAL_CLASS]!r} is not a class label like R3L5")

    cars = _integer_cells(raw, "cars", *CARS_RANGE, problems)
    items = {c: _integer_cells(raw, c, *ITEM_RANGE, problems) for c in ITEM_COLUMNS}
    confidence = raw["confidence"]
    for row in raw.index[(confidence != "") & ~confidence.isin(CONFIDENCE_LETTERS)]:
        problems.add(row, "confidence", f"confidence {confidence[row]!r} is not one of A, B, C (Latin capitals)")
    problems.raise_first(hint=_HINT_MISSING)

    table = pd.DataFrame(
        {
            "row": raw.index.to_numpy(),
            "participant": raw["participant"].to_numpy(),
            "group": pd.Categorical(groups, categories=list(design.groups), ordered=True),
            **({MANUAL_CLASS: raw[MANUAL_CLASS].to_numpy()} if MANUAL_CLASS in raw.columns else {}),
            **{f: _factor_values(v) for f, v in levels.items()},
            "cars": cars.to_numpy(),
            "confidence": confidence.replace("", pd.NA).to_numpy(),
            **{c: v.to_numpy() for c, v in items.items()},
        }
    )
    if len(table) and table["participant"].str.fullmatch(r"\d+").all():
        table["participant"] = table["participant"].astype(int)

    _check_design(table, path, design)
    if participants is not None:
        _check_participants(table, path, participants)
    return table


def _factor_values(values: pd.Series):
    """Declared levels as a column: float when every level is a number, else text/objects."""
    if all(isinstance(v, float) for v in values):
        return values.to_numpy(dtype=float)
    return values.to_numpy(dtype=object)


def _check_group_names(design) -> None:
    if any(same_level(g, ALL_GROUPS) for g in design.groups):
        raise PipelineError(
            f"design.groups names a group {ALL_GROUPS!r}, the label the subjective tables use for all participants together",
            hint="rename that group in params.yaml (and in participants.csv and the questionnaire file)",
        )


def conditions(design) -> list[tuple]:
    """The conditions of the design in table and figure order: first factor slowest.

    Each condition is a tuple of declared levels, one per factor of ``design.factors``.
    """
    return list(itertools.product(*(design.within[f] for f in design.factors)))


def condition_text(design, condition: tuple) -> str:
    """e.g. 'R2L1-0.92': the levels of one condition joined by '-'."""
    return "-".join(level_text(v) for v in condition)


def _check_design(table: pd.DataFrame, path: Path, design) -> None:
    """Every participant: one group and class, no duplicated condition, all conditions present."""
    problems = _Problems(path)
    for column in ("group", MANUAL_CLASS):
        if column not in table.columns:
            continue
        first = table.groupby("participant", sort=False, observed=True)[column].transform("first")
        for idx in table.index[table[column].astype(str) != first.astype(str)]:
            rec = table.loc[idx]
            problems.add(
                int(rec["row"]), column,
                f"participant {rec['participant']} has {column} {rec[column]!r} here but {first[idx]!r} in an earlier row",
            )
    problems.raise_first(hint="a participant belongs to one group and one manual class")

    factors = design.factors
    first_row = table.groupby(["participant", *factors], sort=False)["row"].transform("first")
    for idx in table.index[table["row"] != first_row]:
        rec = table.loc[idx]
        levels = ", ".join(f"{f} {level_text(rec[f])}" for f in factors)
        problems.add(
            int(rec["row"]), "participant",
            f"duplicated row: participant {rec['participant']}, {levels} already in row {int(first_row[idx])}",
        )
    problems.raise_first(hint="keep one row per participant and condition")

    every = conditions(design)
    for participant, rows in table.groupby("participant", sort=False):
        present = set(map(tuple, rows[factors].to_numpy(dtype=object)))
        absent = [condition_text(design, c) for c in every if c not in present]
        if absent:
            problems.add(int(rows["row"].iloc[0]), "/".join(factors),
                         f"participant {participant} has no row for condition(s) {', '.join(absent)}")
    problems.raise_first(
        hint=f"every participant needs all {len(every)} {' x '.join(factors)} rows; "
        "add the row with empty answer cells when the answers are unknown"
    )


def read_participant_groups(path: str | Path, design) -> pd.Series:
    """participants.csv as participant (text) -> declared group (None = no group, e.g. day 1 only).

    A non-empty group that the design does not declare is an error naming the row.
    """
    from pipeline.ingest.manifest import read_participants

    path = Path(path)
    return check_participant_groups(read_participants(path)["group"], path, design)


def check_participant_groups(group: pd.Series, path: Path, design) -> pd.Series:
    """The ``group`` column of one participants.csv (indexed by participant, in file order) as declared groups.

    Parameters
    ----------
    group : the column's text, one cell per participant.
    path : the file, for the error.
    design : the ``design`` section.

    Returns
    -------
    Series
        participant (text) -> the declared group, None where the cell is empty.

    Raises
    ------
    PipelineError
        A non-empty group that ``design.groups`` does not declare (naming the file's row).
    """
    problems = _Problems(path)
    raw = pd.DataFrame({"group": group.to_numpy()}, index=pd.RangeIndex(1, len(group) + 1, name="row"))
    named = raw[raw["group"] != ""]
    groups = pd.Series(None, index=raw.index, dtype=object)
    groups[named.index] = _declared_cells(named, "group", list(design.groups), "design.groups", problems)
    problems.raise_first(hint="a participant without a group (e.g. day 1 only) has an empty group cell")
    return pd.Series(groups.to_numpy(), index=group.index.astype(str), name="group")


def id_key(participant) -> str:
    """A participant id as a comparable text: ``'07'``, ``7`` and ``'7'`` are one participant, ``'P7'`` another."""
    text = str(participant).strip()
    return str(int(text)) if text.isdigit() else text


def _check_participants(table: pd.DataFrame, path: Path, participants: pd.Series) -> None:
    """Each participant of the questionnaires is in participants.csv, in the same group."""
    problems = _Problems(path)
    known = {id_key(p): g for p, g in participants.items()}
    for _, rows in table.groupby("participant", sort=False):
        rec = rows.iloc[0]
        key = id_key(rec["participant"])
        if key not in known:
            problems.add(int(rec["row"]), "participant", f"participant {rec['participant']} is not in participants.csv")
        elif known[key] != rec["group"]:
            problems.add(int(rec["row"]), "group",
                         f"participant {rec['participant']} is in group {rec['group']!r} here but "
                         + (f"{known[key]!r}" if known[key] is not None else "has no group") + " in participants.csv")
    problems.raise_first(hint="the questionnaires and participants.csv must list the same participants in the same groups")


def participants_per_group(table: pd.DataFrame, design, participants: pd.Series | None = None) -> dict[str, int]:
    """How many participants each group has in the experiment.

    From participants.csv when given (its rows per group), else the participants of the
    questionnaire table per group. A group with fewer participants in the questionnaires than
    this number is labelled incomplete in the figures.
    """
    if participants is not None:
        counts = participants.value_counts()
    else:
        counts = table.groupby("group", observed=False)["participant"].nunique()
    return {g: int(counts.get(g, 0)) for g in design.groups}


def score_van_der_laan(table: pd.DataFrame, cfg) -> pd.DataFrame:
    """Van der Laan usefulness and satisfaction scores (Van der Laan et al. 1997).

    usefulness = mean of ``cfg.usefulness_items`` (q1, q3, q5, q7, q9), satisfaction = mean of
    ``cfg.satisfaction_items`` (q2, q4, q6, q8), items coded so that +2 is the positive pole.
    A scale is scored only from a complete item set: one unknown item makes that scale's score
    unknown (NaN). Averaging the remaining items would shift the score towards the answered
    items, i.e. impute the missing one by their mean.

    Returns a copy of ``table`` with the columns ``usefulness`` and ``satisfaction`` added.

    Examples
    --------
    Items 1 .. 9 = (1, 0, 1, 1, 1, 0, 1, 0, 1): usefulness = (1+1+1+1+1)/5 = 1.0 and
    satisfaction = (0+1+0+0)/4 = 0.25.
    """
    scored = table.copy()
    for scale, items in (("usefulness", cfg.usefulness_items), ("satisfaction", cfg.satisfaction_items)):
        unknown = [c for c in items if c not in ITEM_COLUMNS]
        if unknown:
            raise PipelineError(f"subjective.{scale}_items names unknown item(s) {', '.join(unknown)}", hint="items are q1 .. q9")
        scored[scale] = scored[list(items)].mean(axis=1, skipna=False)
    return scored
