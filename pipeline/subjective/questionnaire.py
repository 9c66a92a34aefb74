"""Reading, validating and scoring the questionnaire table.

The table is long format, one row per participant and condition (hcr x ff), with the CARS
rating, its confidence letter and the nine Van der Laan items (see data/raw/README.md).
An empty cell means the answer is unknown; it stays missing (NaN) and is never imputed.
Everything else that is wrong is a :class:`~pipeline.errors.PipelineError` naming the file,
the 1-based data row (header excluded; the file line is row + 1) and the column.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError

ID_COLUMNS = ("participant", "group", "manual_class", "hcr", "ff")
ITEM_COLUMNS = tuple(f"q{i}" for i in range(1, 10))
REQUIRED_COLUMNS = (*ID_COLUMNS, "cars", "confidence", *ITEM_COLUMNS)

CARS_RANGE = (1, 10)
ITEM_RANGE = (-2, 2)
CONFIDENCE_LETTERS = ("A", "B", "C")
_MANUAL_CLASS = re.compile(r"^R\d+L\d+$")
_HINT_MISSING = "leave a cell empty when the answer is unknown"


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


def _read_raw(path: Path) -> pd.DataFrame:
    if not path.exists():
        raise PipelineError("questionnaire file not found", file=path, hint="pass the file with --data or set experiment.questionnaires")
    try:
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, na_filter=False, skip_blank_lines=False, encoding="utf-8-sig")
    except pd.errors.EmptyDataError:
        raise PipelineError("the file is empty", file=path) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        raise PipelineError(f"not a readable CSV table: {err}", file=path, hint="save it as UTF-8 CSV with a header row") from None
    raw.columns = [str(c).strip() for c in raw.columns]
    missing = [c for c in REQUIRED_COLUMNS if c not in raw.columns]
    if missing:
        raise PipelineError(
            f"missing column(s) {', '.join(missing)}",
            file=path,
            column=missing[0],
            hint=f"the header must hold: {', '.join(REQUIRED_COLUMNS)}",
        )
    unknown = [c for c in raw.columns if c not in REQUIRED_COLUMNS]
    if unknown:
        raise PipelineError(
            f"unknown column(s) {', '.join(unknown)}",
            file=path,
            column=unknown[0],
            hint=f"expected exactly: {', '.join(REQUIRED_COLUMNS)} (misspelt?)",
        )
    raw = raw[list(REQUIRED_COLUMNS)].apply(lambda col: col.str.strip())
    # 1-based data row numbers of the file, kept through dropping blank lines.
    raw.index = pd.RangeIndex(1, len(raw) + 1, name="row")
    raw = raw[(raw != "").any(axis=1)]
    if raw.empty:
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


def _level_cells(raw: pd.DataFrame, column: str, levels: list[str], problems: _Problems) -> None:
    for row in raw.index[~raw[column].isin(levels)]:
        problems.add(row, column, f"unknown {column} {raw.at[row, column]!r}: must be one of {', '.join(levels)}")


def read_questionnaires(path: str | Path, cfg) -> pd.DataFrame:
    """Read and validate the questionnaire CSV.

    Parameters
    ----------
    path : the CSV file (columns participant, group, manual_class, hcr, ff, cars, confidence,
        q1 .. q9).
    cfg : the ``subjective`` config section (levels of group, hcr and ff).

    Returns
    -------
    DataFrame, one row per participant and condition, in file order, with ``group`` and
    ``hcr`` as ordered categoricals, ``ff`` equal to the configured gain, ``cars`` and the
    items as float (NaN = unknown), ``confidence`` as a string (NA = unknown) and ``row``, the
    data row of the file.

    Raises
    ------
    PipelineError naming file, row and column for: a missing or unknown column; an answer out of
    range (cars 1..10, items -2..2, integers; confidence A/B/C); a non-numeric cell; an unknown
    group, hcr or ff; an empty identifying cell; a participant whose group or manual class
    changes between rows; duplicated participant x condition rows; a participant without all
    hcr x ff rows. Empty answer cells are allowed (missing).
    """
    path = Path(path)
    raw = _read_raw(path)
    problems = _Problems(path)

    for row in raw.index[raw["participant"] == ""]:
        problems.add(row, "participant", "participant is empty; it identifies the row and cannot be missing")
    _level_cells(raw, "group", list(cfg.groups), problems)
    _level_cells(raw, "hcr", list(cfg.hcrs), problems)
    for row in raw.index[~raw["manual_class"].str.match(_MANUAL_CLASS)]:
        problems.add(row, "manual_class", f"manual_class {raw.at[row, 'manual_class']!r} is not a class label like R3L5")

    ff_text = raw["ff"]
    ff_values = pd.to_numeric(ff_text.where(ff_text != ""), errors="coerce")
    gains = np.asarray(cfg.ff_gains, dtype=float)
    match = np.isclose(ff_values.to_numpy()[:, None], gains[None, :], rtol=0, atol=1e-9)
    for row in raw.index[~match.any(axis=1)]:
        problems.add(row, "ff", f"unknown ff {ff_text[row]!r}: must be one of {', '.join(f'{g:g}' for g in gains)}")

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
            "group": pd.Categorical(raw["group"], categories=list(cfg.groups), ordered=True),
            "manual_class": raw["manual_class"].to_numpy(),
            "hcr": pd.Categorical(raw["hcr"], categories=list(cfg.hcrs), ordered=True),
            "ff": gains[match.argmax(axis=1)],
            "cars": cars.to_numpy(),
            "confidence": confidence.replace("", pd.NA).to_numpy(),
            **{c: v.to_numpy() for c, v in items.items()},
        }
    )
    if table["participant"].str.fullmatch(r"\d+").all():
        table["participant"] = table["participant"].astype(int)

    _check_design(table, path, cfg)
    return table


def _check_design(table: pd.DataFrame, path: Path, cfg) -> None:
    """Every participant: one group and class, no duplicated condition, all conditions present."""
    problems = _Problems(path)
    for column in ("group", "manual_class"):
        first = table.groupby("participant", sort=False, observed=True)[column].transform("first")
        for idx in table.index[table[column].astype(str) != first.astype(str)]:
            rec = table.loc[idx]
            problems.add(
                int(rec["row"]), column,
                f"participant {rec['participant']} has {column} {rec[column]!r} here but {first[idx]!r} in an earlier row",
            )
    problems.raise_first(hint="a participant belongs to one group and one manual class")

    keys = ["participant", "hcr", "ff"]
    first_row = table.groupby(keys, observed=True, sort=False)["row"].transform("first")
    for idx in table.index[table["row"] != first_row]:
        rec = table.loc[idx]
        problems.add(
            int(rec["row"]), "participant",
            f"duplicated row: participant {rec['participant']}, hcr {rec['hcr']}, ff {rec['ff']:g} "
            f"already in row {int(first_row[idx])}",
        )
    problems.raise_first(hint="keep one row per participant and condition")

    conditions = pd.MultiIndex.from_product([list(cfg.hcrs), list(cfg.ff_gains)], names=["hcr", "ff"])
    for participant, rows in table.groupby("participant", sort=False):
        present = pd.MultiIndex.from_frame(rows[["hcr", "ff"]].astype({"hcr": str}))
        absent = [f"{h}-{f:g}" for h, f in conditions if (h, f) not in present]
        if absent:
            problems.add(int(rows["row"].iloc[0]), "hcr/ff",
                         f"participant {participant} has no row for condition(s) {', '.join(absent)}")
    problems.raise_first(
        hint=f"every participant needs all {len(conditions)} hcr x ff rows; "
        "add the row with empty answer cells when the answers are unknown"
    )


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
