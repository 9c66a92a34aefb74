"""A failed stage leaves a marker, ``.hsc/failed/<stage>.json``, under ``hsc run`` and ``dvc repro`` alike.

``hsc <stage>`` (:func:`pipeline.cli.main`) writes it when the stage fails, whoever ran it, and
puts the banner on the existing report at once; a successful run of the stage (or ``hsc run``
finding it up to date) removes it. Every report built while a marker is there carries the
banner (:func:`pipeline.report.build.with_failure_banner`), so after ``dvc repro`` stops at a
failed stage, the next report says so too.
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path

FAILED = Path(".hsc") / "failed"


def mark_failed(stage: str, hint: str, root: Path = Path("."), report: str = "reports/index.html") -> Path:
    """Leave the marker of ``stage`` and put the banner on the existing report."""
    from pipeline.io import write_json
    from pipeline.report.banner import mark_report_failed

    when = datetime.now(timezone.utc).isoformat(timespec="seconds")
    path = write_json({"stage": stage, "when": when, "hint": hint}, root / FAILED / f"{stage}.json")
    mark_report_failed(root / report, stage, when, hint)
    return path


def clear_failed(stage: str, root: Path = Path(".")) -> None:
    (root / FAILED / f"{stage}.json").unlink(missing_ok=True)


def failed_stages(root: Path = Path(".")) -> list[dict]:
    """The markers there are (oldest first)."""
    found = []
    for path in sorted((root / FAILED).glob("*.json")):
        try:
            marker = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(marker, dict) and {"stage", "when", "hint"} <= set(marker):
            found.append(marker)
    return sorted(found, key=lambda m: str(m["when"]))
