"""The banner a failed stage puts on the existing report (its numbers are no longer current).

Written by the stage runner (:mod:`pipeline.workflow.stages`) the moment a stage fails, and
removed by the next successful ``hsc report``. It lives apart from :mod:`pipeline.report.build`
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
    is no report at ``report_path``. The next successful ``hsc report`` writes a fresh report
    without it.
    """
    from pipeline.io import write_text

    report_path = Path(report_path)
    if not report_path.is_file():
        return False
    text = report_path.read_text(encoding="utf-8")
    when_text = when.isoformat(timespec="seconds") if isinstance(when, datetime) else str(when)
    banner = (f"{FAILED_BEGIN}<div class='failed' role='alert' id='failed-stage' style='border:3px solid #b00000;"
              f"background:#ffe9e9;padding:.6em 1em;margin:1em 0;font-weight:bold'>Stage <code>{html.escape(stage)}</code> "
              f"failed at {html.escape(when_text)}: the results below come from an earlier run and may be out of date. "
              f"Fix the error and run <code>{html.escape(command_hint)}</code>.</div>{FAILED_END}")
    start, end = text.find(FAILED_BEGIN), text.find(FAILED_END)
    if start != -1 and end != -1:
        text = text[:start] + banner + text[end + len(FAILED_END):]
    else:
        m = re.search(r"<body[^>]*>", text, flags=re.IGNORECASE)
        at = m.end() if m else 0
        text = text[:at] + banner + text[at:]
    write_text(text, report_path)
    return True
