"""``hsc subjective``: CARS and Van der Laan analysis of the questionnaire table."""

from __future__ import annotations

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
    from pipeline.subjective.stage import run

    return run(params, paths(args))


def paths(args):
    """The stage's :class:`~pipeline.subjective.stage.Paths` from the parsed options."""
    from pipeline.subjective.stage import Paths

    given = {"data": args.data, "participants": args.participants, "added_dir": args.added_dir, "out_dir": args.out_dir}
    return Paths(**{key: value for key, value in given.items() if value is not None})
