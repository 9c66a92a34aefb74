"""``hsc run``, ``hsc schedule``, ``hsc add-participant``, ``hsc dvc-yaml``."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("schedule", help="counterbalanced condition order for new participants (CSV for the experimenter)")
    p.add_argument("--participants", required=True,
                   help="a number N (participants 1..N) or a comma-separated list of ids")
    p.add_argument("--group", default="all", help="group of these participants (each group is balanced on its own)")
    p.add_argument("--manifest", default=None,
                   help="existing runs.csv + participants.csv: continue each group's balance after the participants already there")
    p.add_argument("--out", default="-", help="output CSV (default: standard output)")
    p.set_defaults(handler=_schedule)


def _schedule(args, params) -> int:
    import sys
    from pathlib import Path

    import pandas as pd

    from pipeline.errors import PipelineError
    from pipeline.io import write_csv
    from pipeline.workflow.schedule import schedule

    spec = args.participants.strip()
    if spec.isdigit():
        ids = [str(i) for i in range(1, int(spec) + 1)]
    else:
        ids = [s.strip() for s in spec.split(",") if s.strip()]
    if not ids:
        raise PipelineError("--participants needs a number or a list of ids")
    start = {}
    if args.manifest:
        parts_file = Path(args.manifest).with_name("participants.csv")
        if not parts_file.exists():
            raise PipelineError("participants.csv not found beside the manifest", file=parts_file)
        runs = pd.read_csv(args.manifest, dtype={"participant": str})
        parts = pd.read_csv(parts_file, dtype={"participant": str})
        day2 = set(runs.loc[runs["day"] == 2, "participant"])
        already = parts[parts["participant"].isin(day2)]
        start = already.groupby("group").size().to_dict()
        clash = sorted(set(ids) & set(parts["participant"]))
        if clash:
            raise PipelineError(f"participant(s) {clash} already exist", file=parts_file, hint="choose new ids")
    table = schedule(ids, [args.group] * len(ids), start)
    if args.out == "-":
        table.to_csv(sys.stdout, index=False)
    else:
        write_csv(table, args.out)
        print(f"wrote {args.out}: {len(ids)} participant(s), {len(table)} runs")
    return 0
