"""A failing stage marks the existing report at once (mark_report_failed)."""

from datetime import datetime, timezone

from pipeline.report.banner import FAILED_BEGIN, mark_report_failed

PAGE = "<!DOCTYPE html><html><head><title>r</title></head><body class='x'><h1>Results</h1><p>F = 3.2</p></body></html>"


def test_banner_inserted_after_body_and_replaced(tmp_path):
    report = tmp_path / "reports/index.html"
    report.parent.mkdir(parents=True)
    report.write_text(PAGE)
    when = datetime(2024, 5, 1, 12, 30, tzinfo=timezone.utc)
    assert mark_report_failed(report, "metrics", when, "hsc run") is True
    text = report.read_text()
    assert text.index("<body class='x'>") < text.index(FAILED_BEGIN) < text.index("<h1>Results</h1>")
    assert "Stage <code>metrics</code> failed at 2024-05-01T12:30:00+00:00" in text
    assert "run <code>hsc run</code>" in text
    assert text.replace(text[text.index(FAILED_BEGIN):text.index("<h1>")], "") == PAGE  # nothing else changed
    # a second failure replaces the banner: one banner, the latest stage
    assert mark_report_failed(report, "objective", "2024-05-02 08:00", "hsc run --only objective")
    text = report.read_text()
    assert text.count(FAILED_BEGIN) == 1
    assert "<code>objective</code> failed at 2024-05-02 08:00" in text and "metrics" not in text
    assert [p.name for p in report.parent.iterdir()] == ["index.html"]  # no temporary file left


def test_no_report_no_banner(tmp_path):
    report = tmp_path / "reports/index.html"
    assert mark_report_failed(report, "ingest", "now", "hsc run") is False
    assert not report.exists() and not report.parent.exists()


def test_stage_name_is_escaped(tmp_path):
    report = tmp_path / "index.html"
    report.write_text(PAGE)
    mark_report_failed(report, "<script>", "now", "a & b")
    text = report.read_text()
    assert "<script>" not in text and "&lt;script&gt;" in text and "a &amp; b" in text
