"""`hsc init`'s .gitignore: what the pipeline derives (outputs, caches, run records) stays out of git."""

import shutil
import subprocess

import pytest

from pipeline.workflow.init import init_project


@pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")
def test_init_gitignore_ignores_derived_files_and_keeps_the_raw_data(tmp_path):
    proj = init_project(tmp_path / "lab")
    assert "/data/cache/\n" in (proj / ".gitignore").read_text()
    subprocess.run(["git", "init", "-q"], cwd=proj, check=True)
    paths = ["data/cache/metrics/x.bin", "data/processed/runs/a.parquet", "reports/index.html", ".hsc/code/ingest.json",
             "data/raw/runs.csv", "data/raw/participants.csv", "params.yaml", "dvc.yaml", "data/processed/.gitkeep"]
    proc = subprocess.run(["git", "check-ignore", "--no-index", *paths], cwd=proj, capture_output=True, text=True)
    assert proc.stdout.split() == paths[:4]
