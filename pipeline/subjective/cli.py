"""``hsc subjective``: CARS and Van der Laan analysis of the questionnaire table."""

from __future__ import annotations

from pathlib import Path


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "subjective",
        help="CARS / Van der Laan: validation, scores, Kruskal-Wallis, Friedman, reliability, figures",
        description=(
            "Validate the questionnaire CSV, score usefulness and satisfaction, and write "
            "Kruskal-Wallis (groups), Friedman (HCRs), descriptives and Cronbach's alpha tables "
            "to OUT_DIR/tables and the CARS and satisfaction-usefulness figures to OUT_DIR/figures. "
            "Nothing is written when the input is invalid."
        ),
    )
    parser.add_argument("--data", metavar="FILE", default=None,
                        help="questionnaire CSV (default: experiment.questionnaires of params.yaml)")
    parser.add_argument("--out-dir", metavar="DIR", default="reports", help="output folder (default: reports)")
    parser.set_defaults(handler=_handle)


def _handle(args, params) -> int:
    from pipeline.subjective.run import run_subjective

    cfg = params.subjective
    data = Path(args.data if args.data is not None else params.experiment.questionnaires)
    out = Path(args.out_dir)
    written = run_subjective(cfg, data, out / "tables", out / "figures")
    for path in written.values():
        print(path)
    return 0
