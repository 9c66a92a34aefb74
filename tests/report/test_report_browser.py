"""The report opens in a real headless browser and shows its tables, figures and provenance."""

import os
import shutil
import subprocess
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from pipeline.config import parse_params
from pipeline.report.build import build_report, provenance

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _make_project(root: Path, synthetic: bool) -> None:
    (root / "reports/tables").mkdir(parents=True)
    (root / "reports/figures").mkdir(parents=True)
    (root / "data/processed/runs").mkdir(parents=True)
    pd.DataFrame({"measure": ["cars"], "hcr": ["R4L4"], "ff": [0.92], "H": [5.125], "df": [1], "p": [0.0236], "sig": ["*"]}).to_csv(
        root / "reports/tables/subjective_kruskal.csv", index=False)
    pd.DataFrame({"run_id": ["a"], "participant": ["1"], "day": [1], "synthetic": [synthetic]}).to_csv(
        root / "data/processed/runs/index.csv", index=False)
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1], color="red", lw=8)
    fig.savefig(root / "reports/figures/cars.png")
    plt.close(fig)


def test_stale_table_is_flagged(tmp_path):
    _make_project(tmp_path, synthetic=False)
    table = tmp_path / "reports/tables/subjective_kruskal.csv"
    q = tmp_path / "data/raw/questionnaires.csv"
    q.parent.mkdir(parents=True)
    q.write_text("participant,group\n")
    old = time.time() - 100
    os.utime(table, (old, old))
    info = provenance(table, tmp_path)
    assert info["stage"] == "subjective"
    assert info["stale"] == ["data/raw/questionnaires.csv"]
    os.utime(q, (old - 100, old - 100))
    assert provenance(table, tmp_path)["stale"] == []


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (make test installs it)")
def test_report_renders_in_headless_chromium(tmp_path):
    _make_project(tmp_path, synthetic=True)
    params = parse_params({})
    out = tmp_path / "reports/index.html"
    out.write_text(build_report(tmp_path, params.report, params.as_dict(), [], out))
    profile = tmp_path / "profile"
    dom = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--dump-dom", out.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    assert "subjective_kruskal" in dom
    assert "5.125" in dom  # the table's value as rendered
    assert "SYNTHETIC DATA" in dom
    assert "data:image/png;base64," in dom
    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--window-size=1200,3000",
                    f"--screenshot={shot}", out.as_uri()], capture_output=True, timeout=120)
    img = plt.imread(shot)
    # the embedded figure's thick red line is on screen: some pixels are pure-ish red
    red = (img[..., 0] > 0.8) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
    assert red.sum() > 200
