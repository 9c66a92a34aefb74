"""The banner a failed stage puts on the existing report (its numbers are no longer current).

Written the moment a stage fails (:func:`pipeline.workflow.failed.mark_failed`, under ``hsc
run`` and ``dvc repro`` alike); every report built while the stage's marker is there carries it
too (:func:`pipeline.report.build.with_failure_banner`). It lives apart from :mod:`pipeline.report.build`
because the report builder reads the stage graph (provenance), so the runner importing the
builder back would close an import circle; this module needs neither.
"""

from __future__ import annotations

import html
import re
from datetime import datetime
from pathlib import Path

FAILED_BEGIN, FAILED_END = "<!-- hsc:failed-stage -->", "<!-- /hsc:failed-stage -->"


def mark_report_failed(report_path: Path, stage: str, when: datetime | str, command_hint: str) -> bool:
    """Put a visible banner on an existing report: ``stage`` failed at ``when``; run ``command_hint``.

    The banner goes right after ``<body>`` (a previous failure banner is replaced, so there is
    at most one), and the file is rewritten atomically. Returns False, doing nothing, when there
    is no report at ``report_path``. The next ``hsc report`` carries it too while the stage's
    marker (``.hsc/failed/<stage>.json``) is there, and is without it once the stage succeeded.
    """
    from pipeline.io import write_text

    report_path = Path(report_path)
    if not report_path.is_file():
        return False
    write_text(banner_into(report_path.read_text(encoding="utf-8"), stage, when, command_hint), report_path)
    return True


def banner_into(text: str, stage: str, when: datetime | str, command_hint: str) -> str:
    """``text`` (a report's HTML) with the failure banner of ``stage`` after ``<body>`` (replacing one there is)."""
    when_text = when.isoformat(timespec="seconds") if isinstance(when, datetime) else str(when)
    banner = (f"{FAILED_BEGIN}<div class='failed' role='alert' id='failed-stage' style='border:3px solid #b00000;"
              f"background:#ffe9e9;padding:.6em 1em;margin:1em 0;font-weight:bold'>Stage <code>{html.escape(stage)}</code> "
              f"failed at {html.escape(when_text)}: the results below come from an earlier run and may be out of date. "
              f"Fix the error and run <code>{html.escape(command_hint)}</code>.</div>{FAILED_END}")
    start, end = text.find(FAILED_BEGIN), text.find(FAILED_END)
    if start != -1 and end != -1:
        return text[:start] + banner + text[end + len(FAILED_END):]
    m = re.search(r"<body[^>]*>", text, flags=re.IGNORECASE)
    at = m.end() if m else 0
    return text[:at] + banner + text[at:]
