"""Counterbalanced condition orders for new participants.

The thesis orders its 8 conditions (4 reference trajectories x 2 feedforward gains) from a
4x4 Latin square over the HCRs, both gains of an HCR run back to back. We use a *balanced*
(Williams) Latin square: every HCR appears once in every position and follows every other HCR
exactly once across 4 participants, so first-order carry-over is balanced too. The order of the
two gains within an HCR block alternates between successive squares, so 8 participants of a
group balance both. Participants are assigned rows in turn within their group, so each group
is balanced on its own.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError

HCRS = ("R4L4", "R3L5", "R2L1", "Personalised")
FF_GAINS = (0.5, 0.92)
TRAINING = (("manual", None), ("R4L4", 0.92))


def williams_square(n: int) -> np.ndarray:
    """Rows of a balanced Latin square of order ``n`` (Williams 1949), as 0-based indices.

    For even ``n`` the first row is 0, 1, n-1, 2, n-2, ... and row i adds i (mod n); every
    element then appears once per column and precedes every other element exactly once.
    For odd ``n`` the square and its mirror image are stacked (2n rows), which balances
    carry-over over both.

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


def condition_order(index: int, hcrs=HCRS, ff_gains=FF_GAINS) -> list[tuple[str, float]]:
    """The condition sequence of the ``index``-th participant (0-based) of a group."""
    square = williams_square(len(hcrs))
    row = square[index % len(square)]
    ff_order = list(ff_gains) if (index // len(square)) % 2 == 0 else list(ff_gains)[::-1]
    return [(hcrs[h], ff) for h in row for ff in ff_order]


def schedule(participants: list[str], groups: list[str], start_index: dict[str, int] | None = None) -> pd.DataFrame:
    """Per participant the training runs and the 8 conditions in counterbalanced order.

    ``start_index`` gives, per group, how many participants of that group were scheduled
    before (so a new participant continues the group's balance).
    """
    if len(participants) != len(groups):
        raise PipelineError("one group per participant is needed")
    if len(set(participants)) != len(participants):
        dup = pd.Series(participants)[pd.Series(participants).duplicated()].iloc[0]
        raise PipelineError(f"participant {dup} is listed twice")
    counters = dict(start_index or {})
    rows = []
    for pid, group in zip(participants, groups):
        k = counters.get(group, 0)
        counters[group] = k + 1
        position = 0
        for hcr, ff in TRAINING:
            position += 1
            rows.append(dict(participant=pid, group=group, position=position, training=True,
                             hcr="" if hcr == "manual" else hcr, ff=ff, square_row=""))
        for hcr, ff in condition_order(k):
            position += 1
            rows.append(dict(participant=pid, group=group, position=position, training=False,
                             hcr=hcr, ff=ff, square_row=k % 4 + 1))
    return pd.DataFrame(rows)
