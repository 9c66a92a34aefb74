"""User-facing errors.

Every error a researcher can cause with their data or parameters is a :class:`PipelineError`:
the CLI prints it without a traceback and exits with status 2. The message names where the
problem is (file, row, column/channel) and what to do about it.
"""

from __future__ import annotations

from pathlib import Path


class PipelineError(Exception):
    """An actionable error about inputs or parameters.

    Parameters
    ----------
    message : what is wrong.
    file : the file concerned, if any.
    row : 1-based data row (header excluded) or a row label, if any.
    column : column or channel name, if any.
    hint : what the user should do.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        row: int | str | None = None,
        column: str | None = None,
        hint: str | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.row = row
        self.column = column
        self.hint = hint
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file)
        if self.row is not None:
            where.append(f"row {self.row}")
        if self.column is not None:
            where.append(f"column '{self.column}'")
        text = (": ".join([", ".join(where), self.message]) if where else self.message)
        if self.hint:
            text += f" -- {self.hint}"
        return text
