"""Counterbalanced condition orders for new participants, from the design (``design`` in params.yaml).

The haptic session's conditions are the combinations of the design's within factors. The
FIRST within factor is counterbalanced with a *balanced* (Williams) Latin square: every level
appears once in every position and follows every other level exactly once across a square's
rows, so first-order carry-over is balanced too. The other factors are blocked inside it:
all their combinations run back to back within each level of the first factor, in an order
that moves to the next row of a second Williams square over those combinations after each
complete square of the first. For the thesis (hcr x ff) that is a 4x4 square over the HCRs,
both gains of an HCR back to back, the gain order alternating every 4 participants, so 8
participants of a group balance both. Participants are assigned rows in turn within their
group, so each group is balanced on its own (``start_index`` continues a group's balance
after the participants it already has).

Each participant starts with the training runs: a manual warm-up drive (no support; on by
default, as in the thesis) and then ``design.training`` in order.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.experiment import level_text


def williams_square(n: int) -> np.ndarray:
    """Rows of a balanced Latin square of order ``n`` (Williams 1949), as 0-based indices.

    For even ``n`` the first row is 0, 1, n-1, 2, n-2, ... and row i adds i (mod n); every
    element then appears once per column and precedes every other element exactly once.
    For odd ``n`` the square and its mirror image are stacked (2n rows), which balances
    carry-over over both.

    Reference: Williams, E. J. (1949). Experimental designs balanced for the estimation of
    residual effects of treatments. Australian Journal of Scientific Research A, 2(2), 149-168.

    >>> williams_square(4).tolist()
    [[0, 1, 3, 2], [1, 2, 0, 3], [2, 3, 1, 0], [3, 0, 2, 1]]
    """
    if n < 1:
        raise PipelineError(f"a Latin square needs at least one condition, got {n}")
    first = [0]
    lo, hi = 1, n - 1
    for k in range(1, n):
        if k % 2:
            first.append(lo)
            lo += 1
        else:
            first.append(hi)
            hi -= 1
    square = (np.asarray(first)[None, :] + np.arange(n)[:, None]) % n
    if n % 2:
        square = np.vstack([square, square[:, ::-1]])
    return square


def condition_order(index: int, design) -> list[tuple]:
    """The condition sequence of the ``index``-th participant (0-based) of a group.

    Each condition is a tuple of declared levels, one per factor of ``design.factors``. The
    first factor's levels follow row ``index mod rows`` of its Williams square; within each,
    the combinations of the other factors follow row ``(index div rows) mod rows'`` of the
    Williams square over those combinations.
    """
    first, *others = design.factors
    outer = list(design.within[first])
    inner = list(itertools.product(*(design.within[f] for f in others)))
    square = williams_square(len(outer))
    inner_square = williams_square(len(inner))
    row = square[index % len(square)]
    inner_row = inner_square[(index // len(square)) % len(inner_square)]
    return [(outer[h], *inner[i]) for h in row for i in inner_row]


def square_rows(design) -> int:
    """Rows of the first factor's square: participants per group that balance the first factor."""
    return len(williams_square(len(design.within[design.factors[0]])))


def _unset(design, factor: str):
    """The cell of a factor a run does not set: NaN for a numeric factor, '' for a named one."""
    return math.nan if all(isinstance(v, float) for v in design.within[factor]) else ""


def _training_runs(design, manual_warmup: bool) -> list[dict]:
    runs = [{f: _unset(design, f) for f in design.factors}] if manual_warmup else []
    for condition in design.training:
        run = {f: _unset(design, f) for f in design.factors}
        for factor, value in condition.items():
            level = design.level(factor, value)
            if level is None:
                raise PipelineError(
                    f"design.training condition {condition} names {factor} {value!r}, not a declared level",
                    hint=f"{factor} levels are {', '.join(design.level_names(factor))} (design.within in params.yaml)")
            run[factor] = level
        runs.append(run)
    return runs


def declared_group(design, group: str) -> str:
    """The design's name of ``group``; an undeclared group is an error listing the declared ones."""
    found = design.group(group)
    if found is None:
        raise PipelineError(f"group {group!r} is not a group of the design",
                            hint=f"declared groups: {', '.join(design.groups)} (design.groups in params.yaml)")
    return found


def schedule(participants: list[str], groups: list[str], design, start_index: dict[str, int] | None = None,
             manual_warmup: bool = True) -> pd.DataFrame:
    """Per participant the training runs and every condition of the design in counterbalanced order.

    Parameters
    ----------
    participants : new participant ids.
    groups : the group of each participant (one of ``design.groups``).
    design : the ``design`` section (within factors and levels, training conditions).
    start_index : per group, how many participants of that group were scheduled before (so a
        new participant continues the group's balance).
    manual_warmup : start with a manual drive without support (the thesis's first training run).

    Returns
    -------
    DataFrame with columns ``participant, group, position, training, <factors>, square_row``
    (``square_row`` = 1-based row of the first factor's square; empty for training runs).
    """
    if len(participants) != len(groups):
        raise PipelineError("one group per participant is needed")
    if len(set(participants)) != len(participants):
        dup = pd.Series(participants)[pd.Series(participants).duplicated()].iloc[0]
        raise PipelineError(f"participant {dup} is listed twice")
    groups = [declared_group(design, g) for g in groups]
    training = _training_runs(design, manual_warmup)
    n_rows = square_rows(design)
    counters = {declared_group(design, g): k for g, k in (start_index or {}).items()}
    rows = []
    for pid, group in zip(participants, groups):
        k = counters.get(group, 0)
        counters[group] = k + 1
        position = 0
        for run in training:
            position += 1
            rows.append(dict(participant=pid, group=group, position=position, training=True, **run, square_row=""))
        for condition in condition_order(k, design):
            position += 1
            rows.append(dict(participant=pid, group=group, position=position, training=False,
                             **dict(zip(design.factors, condition)), square_row=k % n_rows + 1))
    return pd.DataFrame(rows, columns=["participant", "group", "position", "training", *design.factors, "square_row"])


def as_written(table: pd.DataFrame, design) -> pd.DataFrame:
    """The schedule with levels as the design writes them (gain 1, not 1.0; unset cells empty)."""
    def text(value):
        return "" if (isinstance(value, float) and math.isnan(value)) or value == "" else level_text(value)

    return table.assign(**{f: table[f].map(text) for f in design.factors})
