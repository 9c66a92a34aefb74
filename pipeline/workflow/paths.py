"""Where a project's derived files go, relative to the project folder (the same in every project)."""

from __future__ import annotations

from pathlib import Path

PROCESSED = "data/processed"
RUNS = f"{PROCESSED}/runs"
ADDED = "data/raw/added"
REPORTS = "reports"
TABLES = f"{REPORTS}/tables"
FIGURES = f"{REPORTS}/figures"
CODE_STAMPS = ".hsc/code"


def manifest_folder(params) -> str:
    """The folder of the experiment's manifest: its logs, participants.csv and the manifest itself."""
    parent = Path(params.experiment.manifest).parent.as_posix()
    return parent if parent not in ("", ".") else params.experiment.manifest
