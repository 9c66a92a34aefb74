"""``hsc subjective``: CARS and Van der Laan analysis of the questionnaire table."""

from __future__ import annotations

from pathlib import Path


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "subjective",
        help="CARS / Van der Laan: validation, scores, Kruskal-Wallis, Friedman, reliability, figures",
        description=(
            "Validate the questionnaire CSV, score usefulness and satisfaction, and write "
            "Kruskal-Wallis (groups), Friedman (across subjective.friedman_across), descriptives and Cronbach's alpha tables "
            "to OUT_DIR/tables and the CARS and satisfaction-usefulness figures to OUT_DIR/figures. "
            "Nothing is written when the input is invalid."
        ),
    )
    parser.add_argument("--data", metavar="FILE", default=None,
                        help="questionnaire CSV (default: experiment.questionnaires of params.yaml)")
    parser.add_argument("--participants", metavar="FILE", default=None,
                        help="participants.csv: the participants per group (default: the one beside experiment.manifest "
                             "when experiment.source is manifest and it exists; else counted from the questionnaire file)")
    parser.add_argument("--added-dir", metavar="DIR", default=None,
                        help="participants added with `hsc add-participant` (their participants.csv and questionnaires.csv "
                             "are read too; default: data/raw/added)")
    parser.add_argument("--out-dir", metavar="DIR", default="reports", help="output folder (default: reports)")
    parser.set_defaults(handler=_handle)


def _handle(args, params) -> int:
    from pipeline.subjective.tables import run_subjective
    from pipeline.workflow.paths import ADDED

    data = args.data if args.data is not None else params.experiment.questionnaires
    if data is None:
        from pipeline.errors import PipelineError

        raise PipelineError("no questionnaire file: experiment.questionnaires is null", hint="pass --data FILE or set experiment.questionnaires")
    out = Path(args.out_dir)
    written = run_subjective(params.subjective, params.design, Path(data), out / "tables", out / "figures",
                             participants=_participants_file(args, params), figures_cfg=params.figures,
                             added_dir=Path(args.added_dir if args.added_dir is not None else ADDED))
    for path in written.values():
        print(path)
    return 0


def _participants_file(args, params) -> Path | None:
    """participants.csv to count the groups from; none for the demo (synthetic manifest, real questionnaires)."""
    if args.participants is not None:
        return Path(args.participants)
    if params.experiment.source != "manifest":
        return None
    beside = Path(params.experiment.manifest).with_name("participants.csv")
    return beside if beside.exists() else None
