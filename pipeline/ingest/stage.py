"""The ingest stage's entry: raw logs of a manifest -> canonical Parquet runs + index.csv.

``hsc ingest`` (:mod:`pipeline.ingest.cli`), ``hsc run`` and the tests call :func:`run`; the work
is :func:`pipeline.ingest.canonical.ingest_manifest`'s.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass


@dataclass(frozen=True)
class Paths:
    """What the ingest stage reads and where it writes (None: from the params).

    Attributes
    ----------
    runs : str or None
        The run manifest (``RUNS.csv``); None: ``experiment.manifest``.
    participants : str or None
        The participant table; None: ``participants.csv`` beside the manifest.
    out : str or None
        Output folder; None: ``ingest.out_dir`` (the step writes :data:`pipeline.workflow.paths.RUNS`).
    extra_manifests : str or None
        A folder whose ``*/runs.csv`` are ingested too (participants added with ``hsc add-participant``).
    """

    runs: str | None = None
    participants: str | None = None
    out: str | None = None
    extra_manifests: str | None = None


def run(params, paths: Paths = Paths(), *, progress: bool = True) -> int:
    """Ingest every run of the manifest(s) and print the summary.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``ingest``, ``road``, ``design``, ``experiment``).
    paths : Paths
        Manifest, participants, output folder, added manifests.
    progress : bool
        Show a progress bar (``--no-progress`` turns it off).

    Returns
    -------
    int
        0 when every run was ingested, 1 when some failed (the others are written).
    """
    from pipeline.ingest.canonical import find_manifests, ingest_manifest

    manifests = [paths.runs or params.experiment.manifest]
    if paths.extra_manifests:
        manifests += find_manifests(paths.extra_manifests)
    summary = ingest_manifest(
        manifests,
        paths.participants,
        paths.out or params.ingest.out_dir,
        params.ingest,
        params.road,
        progress=progress,
        design=params.design,
    )
    print(summary.text(), file=sys.stdout if summary.ok else sys.stderr)
    return 0 if summary.ok else 1
