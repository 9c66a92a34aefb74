"""The subjective stage's entry: CARS and Van der Laan analysis of the questionnaire table.

``hsc subjective`` (:mod:`pipeline.subjective.cli`), ``hsc run`` and the tests call :func:`run`;
the work is :func:`pipeline.subjective.tables.run_subjective`'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pipeline.workflow.paths import ADDED, REPORTS


@dataclass(frozen=True)
class Paths:
    """What the subjective stage reads and writes (None: from the params).

    Attributes
    ----------
    data : str or None
        The questionnaire CSV; None: ``experiment.questionnaires``.
    participants : str or None
        participants.csv, the participants per group; None: the one beside ``experiment.manifest``
        when ``experiment.source`` is manifest and it exists, else counted from the questionnaires.
    added_dir : str
        Participants added with ``hsc add-participant`` (their participants.csv and
        questionnaires.csv are read too).
    out_dir : str
        Output folder: ``tables/`` and ``figures/`` under it.
    """

    data: str | None = None
    participants: str | None = None
    added_dir: str = ADDED
    out_dir: str = REPORTS


def run(params, paths: Paths = Paths()) -> int:
    """Validate and score the questionnaires, write the tables and figures and print their paths.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``subjective``, ``design``, ``experiment``, ``figures``).
    paths : Paths
        Inputs and output folder.

    Returns
    -------
    int
        Exit status, 0.

    Raises
    ------
    PipelineError
        No questionnaire file (``experiment.questionnaires`` null and no ``paths.data``).
    """
    from pipeline.subjective.tables import run_subjective

    data = paths.data if paths.data is not None else params.experiment.questionnaires
    if data is None:
        from pipeline.errors import PipelineError

        raise PipelineError("no questionnaire file: experiment.questionnaires is null", hint="pass --data FILE or set experiment.questionnaires")
    out = Path(paths.out_dir)
    written = run_subjective(params.subjective, params.design, Path(data), out / "tables", out / "figures",
                             participants=participants_file(paths, params), figures_cfg=params.figures,
                             added_dir=Path(paths.added_dir))
    for path in written.values():
        print(path)
    return 0


def participants_file(paths: Paths, params) -> Path | None:
    """participants.csv to count the groups from; none for the demo (synthetic manifest, real questionnaires)."""
    if paths.participants is not None:
        return Path(paths.participants)
    if params.experiment.source != "manifest":
        return None
    beside = Path(params.experiment.manifest).with_name("participants.csv")
    return beside if beside.exists() else None
