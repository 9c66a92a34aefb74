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


def test_init_makes_every_folder_dvc_yaml_depends_on_and_git_keeps_the_metrics(tmp_path):
    """`dvc repro` in a fresh project found no data/raw/added (issue 25); the metrics and plots
    files are kept by git (cache: false), so .gitignore must not hide them."""
    import subprocess

    import yaml

    from pipeline.workflow.init import init_project

    proj = init_project(tmp_path / "lab")
    dvc = yaml.safe_load((proj / "dvc.yaml").read_text())
    for stage in dvc["stages"].values():
        for dep in stage.get("deps", []):
            if not dep.startswith(".hsc/") and not dep.startswith(("data/processed", "reports")):
                assert (proj / dep).exists(), dep
    subprocess.run(["git", "init", "-q"], cwd=proj, check=True)
    for kept in ["reports/metrics.json", "reports/plots/conflict_time_by_condition.csv", "data/raw/added/.gitkeep"]:
        assert subprocess.run(["git", "check-ignore", "-q", kept], cwd=proj).returncode == 1, kept
    for ignored in ["reports/tables/objective_anova.csv", "reports/index.html", "data/processed/curves.csv", ".hsc/lock.yaml"]:
        assert subprocess.run(["git", "check-ignore", "-q", ignored], cwd=proj).returncode == 0, ignored
