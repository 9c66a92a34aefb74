"""Adding a participant to an experiment without touching the existing raw data.

A new participant's logs are copied (never moved) into ``data/raw/added/<id>/`` with their own
``runs.csv`` and ``participants.csv``; the ingest stage reads those manifests beside the main
one. The logs are validated first, in a staging folder: if any run fails, nothing is added.
Re-running the pipeline afterwards (``hsc run`` or ``dvc repro``) processes only the new
participant's runs, because per-run outputs are cached by content, and then recomputes the
group-level tables, figures and report.
"""

from __future__ import annotations

import shutil
import stat
from pathlib import Path

import pandas as pd

from pipeline.errors import PipelineError

RUN_COLUMNS = ["file", "day", "hcr", "ff", "trial", "training"]


def existing_participants(main_manifest: Path, added_dir: Path) -> set[str]:
    """Participant ids already in the experiment (main participants.csv and every added one)."""
    from pipeline.ingest.manifest import read_participants

    files = [main_manifest.with_name("participants.csv"), *sorted(added_dir.glob("*/participants.csv"))]
    ids: set[str] = set()
    for f in files:
        if f.exists():
            ids |= set(read_participants(f).index)
    return ids


def _read_new_runs(logs: Path, runs_file: Path, pid: str) -> pd.DataFrame:
    if not runs_file.exists():
        raise PipelineError("no runs.csv for the new participant's logs", file=runs_file,
                            hint=f"write {runs_file} with columns {', '.join(RUN_COLUMNS)} (file relative to {logs})")
    runs = pd.read_csv(runs_file, dtype=str, keep_default_na=False)
    missing = [c for c in RUN_COLUMNS if c not in runs.columns]
    if missing:
        raise PipelineError(f"missing column(s) {', '.join(missing)}", file=runs_file, hint=f"columns are {', '.join(RUN_COLUMNS)}")
    if "participant" in runs.columns:
        other = runs.loc[runs["participant"].str.strip() != pid, "participant"]
        if len(other):
            row = int(other.index[0]) + 1
            raise PipelineError(f"participant {other.iloc[0]!r} differs from --id {pid}", file=runs_file, row=row, column="participant",
                                hint="one folder of logs per participant")
    runs["participant"] = pid
    for i, name in enumerate(runs["file"], start=1):
        if not (logs / name).is_file():
            raise PipelineError(f"log {name!r} not found in {logs}", file=runs_file, row=i, column="file")
    return runs


def add_participant(pid: str, group: str, logs: str | Path, *, main_manifest: str | Path, added_dir: str | Path,
                    ingest_cfg, road_cfg, info: dict[str, str] | None = None, runs_file: str | Path | None = None) -> Path:
    """Validate and add one participant's logs; returns the participant's folder.

    Raises :class:`PipelineError` (and adds nothing) when the id exists, a log is missing or
    any run fails validation; the message lists every failing run.
    """
    from pipeline.ingest.ingest import ingest_run
    from pipeline.ingest.manifest import read_manifest
    from pipeline.road.geometry import road_from_config

    pid = str(pid).strip()
    if not pid or any(c in pid for c in "/\\ ,"):
        raise PipelineError(f"participant id {pid!r} must be non-empty without spaces, commas or slashes")
    logs = Path(logs)
    added_dir = Path(added_dir)
    main_manifest = Path(main_manifest)
    if pid in existing_participants(main_manifest, added_dir):
        raise PipelineError(f"participant {pid} already exists", hint="choose a new id, or edit the manifest to change an existing participant")
    runs = _read_new_runs(logs, Path(runs_file) if runs_file else logs / "runs.csv", pid)

    target = added_dir / pid
    staging = added_dir / f".staging-{pid}"
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    try:
        for name in runs["file"]:
            dest = staging / Path(name).name
            shutil.copy2(logs / name, dest)
            dest.chmod(dest.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))  # raw data are read-only
        runs["file"] = [Path(n).name for n in runs["file"]]
        runs[["file", "participant", *[c for c in RUN_COLUMNS if c != "file"]]].to_csv(staging / "runs.csv", index=False)
        pd.DataFrame([{"participant": pid, "group": group, **(info or {})}]).to_csv(staging / "participants.csv", index=False)

        road = road_from_config(road_cfg)
        failures = []
        for run in read_manifest(staging / "runs.csv"):
            if run.error is not None:
                failures.append(str(run.error))
                continue
            try:
                ingest_run(run.path, run.meta, ingest_cfg, road)
            except PipelineError as err:
                failures.append(str(err))
        if failures:
            raise PipelineError(f"participant {pid} not added: {len(failures)} run(s) failed validation:\n  " + "\n  ".join(failures),
                                hint="fix the logs or runs.csv and run add-participant again")
        staging.rename(target)
    finally:
        if staging.exists():
            shutil.rmtree(staging)
    return target
