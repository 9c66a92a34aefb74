"""The synth stage's entry: generate the labelled SYNTHETIC demo experiment (raw logs + manifests).

``hsc synth`` (:mod:`pipeline.synth.cli`), ``hsc run`` (through that command) and the tests call
:func:`run`; the work is :func:`pipeline.synth.generate.generate_experiment`'s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass


@dataclass(frozen=True)
class Paths:
    """Where the synth stage writes.

    Attributes
    ----------
    out : str or None
        Output folder of the logs, ``runs.csv`` and ``participants.csv``; None: ``synth.out_dir``
        (the step's output, :data:`pipeline.synth.step.OUT_DIR_PARAM`).
    """

    out: str | None = None


def run(params, paths: Paths = Paths(), *, seed: int | None = None, scale: str | None = None,
        workers: int | None = None) -> int:
    """Generate the synthetic experiment and say what was written.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``synth`` and the sections it simulates with).
    paths : Paths
        Output folder.
    seed, scale, workers : optional
        Overrides of ``synth.seed``, ``synth.scale`` and ``synth.workers`` (``--seed``, ``--scale``,
        ``--workers``).

    Returns
    -------
    int
        Exit status, 0.
    """
    from pipeline.synth.generate import generate_experiment

    out = paths.out or params.synth.out_dir
    t0 = time.perf_counter()
    runs = generate_experiment(params, out, scale=scale, seed=seed, workers=workers)
    dt = time.perf_counter() - t0
    print(f"hsc synth: wrote {len(runs)} SYNTHETIC runs ({runs.attrs['n_samples']:,} samples, "
          f"{runs['participant'].nunique()} participants) to {out} in {dt:.1f} s")
    for w in runs.attrs["warnings"]:
        print(f"hsc synth: warning: {w}")
    return 0
