"""``hsc run``, ``hsc schedule``, ``hsc add-participant``, ``hsc dvc-yaml``."""

from __future__ import annotations

def register(sub) -> None:
    register_run(sub)
    p = sub.add_parser("add-participant", help="validate and add one participant's logs, then re-run what changed")
    p.add_argument("--id", required=True, help="new participant id")
    p.add_argument("--group", required=True, help="the participant's group, one of design.groups")
    p.add_argument("--logs", required=True, help="folder with the participant's logs and a runs.csv (file, day, the design's within factors, trial, training)")
    p.add_argument("--runs", default=None, help="runs.csv if not in --logs")
    p.add_argument("--questionnaires", default=None, metavar="FILE",
                   help="the participant's questionnaire answers (columns of experiment.questionnaires, its rows only; "
                        "default: questionnaires.csv in --logs when there); without answers the participant is a non-respondent")
    p.add_argument("--info", action="append", default=[], metavar="KEY=VALUE", help="extra participants.csv column (age=31, gender=f, ...)")
    p.add_argument("--added-dir", default="data/raw/added", help="where added participants live (default: data/raw/added)")
    p.add_argument("--no-run", action="store_true", help="only add; run `hsc run` or `dvc repro` yourself")
    p.set_defaults(handler=_add_participant)
    p = sub.add_parser("schedule", help="counterbalanced condition order for new participants (CSV for the experimenter)")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--participants", type=int, metavar="N",
                     help="how many new participants: ids 1..N, or, with --manifest, numbered after the largest existing id")
    who.add_argument("--ids", help="comma-separated ids of the new participants (e.g. 86 or 86,87)")
    p.add_argument("--group", default=None,
                   help="group of these participants, one of design.groups (each group is balanced on its own; "
                        "may be left out when the design has one group)")
    p.add_argument("--no-manual-warmup", action="store_true",
                   help="no manual (unsupported) warm-up drive before the design's training conditions")
    p.add_argument("--manifest", default=None,
                   help="existing runs.csv + participants.csv: continue each group's balance after the participants already there")
    p.add_argument("--out", default="-", help="output CSV (default: standard output)")
    p.set_defaults(handler=_schedule)


def _schedule(args, params) -> int:
    import sys
    from pathlib import Path

    from pipeline.errors import PipelineError
    from pipeline.io import write_csv
    from pipeline.workflow.schedule import as_written, declared_group, schedule

    design = params.design
    if args.group is None:
        if len(design.groups) > 1:
            raise PipelineError("--group is needed: the design has several groups",
                                hint=f"one of {', '.join(design.groups)} (design.groups in params.yaml)")
        group = design.groups[0]
    else:
        group = declared_group(design, args.group)
    start: dict[str, int] = {}
    existing: list[str] = []
    if args.manifest:
        from pipeline.ingest.canonical import find_manifests
        from pipeline.ingest.manifest import read_manifest
        from pipeline.subjective.sources import read_all_participants
        from pipeline.workflow.paths import ADDED

        parts_file = Path(args.manifest).with_name("participants.csv")
        parts = read_all_participants(parts_file, ADDED)  # added participants count for the balance and the ids
        existing = list(parts.index)
        haptic_day = design.sessions.haptic
        haptic = {r.meta.participant for manifest in [args.manifest, *find_manifests(ADDED)]
                  for r in read_manifest(manifest, design=design) if r.meta is not None and r.meta.day == haptic_day}
        counts = parts.loc[parts.index.isin(haptic), "group"].value_counts()
        for name, count in counts.items():
            declared = design.group(name)
            if declared is not None:
                start[declared] = start.get(declared, 0) + int(count)
    if args.ids is not None:
        ids = [s.strip() for s in args.ids.split(",") if s.strip()]
        if not ids:
            raise PipelineError("--ids needs at least one id")
    else:
        if args.participants < 1:
            raise PipelineError(f"--participants {args.participants}: give a positive number")
        first = max((int(p) for p in existing if p.isdigit()), default=0) + 1
        ids = [str(i) for i in range(first, first + args.participants)]
    clash = sorted(set(ids) & set(existing))
    if clash:
        raise PipelineError(f"participant(s) {clash} already exist", file=Path(args.manifest).with_name("participants.csv"),
                            hint="choose new ids")
    table = as_written(schedule(ids, [group] * len(ids), design, start, manual_warmup=not args.no_manual_warmup), design)
    if args.out == "-":
        table.to_csv(sys.stdout, index=False)
    else:
        write_csv(table, args.out)
        print(f"wrote {args.out}: {len(ids)} participant(s), {len(table)} runs")
    return 0


def register_run(sub) -> None:
    p = sub.add_parser("run", help="run the whole pipeline (or some stages), skipping what is up to date; like `dvc repro` without DVC")
    p.add_argument("stages", nargs="*", help="stage names (default: all): " )
    p.add_argument("--force", action="store_true", help="re-run even up-to-date stages")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address for per-run stages (default: local processes)")
    p.set_defaults(handler=_run)

    p = sub.add_parser("code-stamps", help="record the package version and each stage's code digest in .hsc/code (the first DVC stage)")
    p.set_defaults(handler=_code_stamps)

    p = sub.add_parser("init", help="create a new experiment project folder (params.yaml, dvc.yaml, data/raw templates)")
    p.add_argument("dir", help="folder of the new project (created; must be empty or absent)")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder (existing files are kept)")
    p.set_defaults(handler=_init, needs_params=False)

    p = sub.add_parser("dvc-yaml", help="write dvc.yaml from the stage declarations (pipeline/<stage>/step.py) and params.yaml")
    p.add_argument("--out", default="dvc.yaml")
    p.add_argument("--check", action="store_true", help="exit 1 if the file differs instead of writing it")
    p.set_defaults(handler=_dvc_yaml)


def _run(args, params) -> int:
    from pipeline import parallel
    from pipeline.config import defaults_note, load_params
    from pipeline.workflow.runner import run_pipeline
    from pipeline.workflow.stages import stage_by_name, stages_for

    params = load_params(args.params) if params is None else params  # read once: every stage runs on these values
    for name in args.stages:
        stage_by_name(name, params)  # unknown names are an error before anything runs
    if args.scheduler:
        parallel.set_scheduler(args.scheduler)
    note = defaults_note(params)
    if note:
        print(f"hsc run: {note}")
    _refresh_dvc_yaml(params)
    ran = run_pipeline(params, args.params, only=args.stages or None, force=args.force)
    total = len(args.stages) or len(stages_for(params)) - 1
    print(f"hsc run: {len(ran)} of {total} stage(s) ran: {', '.join(ran) or 'nothing to do'}")
    return 0


def _refresh_dvc_yaml(params, path: str = "dvc.yaml") -> None:
    """Keep dvc.yaml the graph of this experiment (it changes with `experiment` and `design`)."""
    from pathlib import Path

    from pipeline.io import write_text
    from pipeline.workflow.stages import dvc_yaml

    target = Path(path)
    if not target.exists():
        return
    text = dvc_yaml(params)
    if target.read_text() != text:
        write_text(text, target)
        print(f"hsc run: {path} regenerated for this experiment's stages")


def _code_stamps(args, params) -> int:
    from pipeline.workflow.stages import write_code_stamps

    stamps = write_code_stamps(params)
    print(f"hsc code-stamps: {len(stamps)} stage code stamps in .hsc/code")
    return 0


def _init(args, params) -> int:
    from pipeline.workflow.init import init_project

    folder = init_project(args.dir, force=args.force)
    print(f"hsc init: new experiment project in {folder}\n"
          f"next: put your logs and runs.csv, participants.csv, questionnaires.csv in {folder}/data/raw "
          f"(see its README.md), edit {folder}/params.yaml (experiment, design, ingest.columns), then `cd {folder} && hsc run`")
    return 0


def _dvc_yaml(args, params) -> int:
    from pathlib import Path

    from pipeline.io import write_text
    from pipeline.workflow.stages import dvc_yaml

    text = dvc_yaml(params)
    if args.check:
        current = Path(args.out).read_text() if Path(args.out).exists() else ""
        if current != text:
            print(f"{args.out} is out of date: run `hsc dvc-yaml`")
            return 1
        return 0
    write_text(text, args.out)
    print(f"wrote {args.out}")
    return 0


def _add_participant(args, params) -> int:
    from pathlib import Path

    from pipeline.errors import PipelineError
    from pipeline.workflow.add_participant import add_participant
    from pipeline.workflow.runner import run_pipeline

    info = {}
    for item in args.info:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise PipelineError(f"--info {item!r} is not KEY=VALUE")
        info[key.strip()] = value.strip()
    answers = args.questionnaires
    if params.experiment.questionnaires is None:
        if answers is not None:
            raise PipelineError("--questionnaires: the experiment has no questionnaires (experiment.questionnaires is null)",
                                hint="leave out --questionnaires, or set experiment.questionnaires in params.yaml")
        if (Path(args.logs) / "questionnaires.csv").is_file():
            print(f"hsc add-participant: {Path(args.logs) / 'questionnaires.csv'} not added: experiment.questionnaires is null")
        answers = False
    folder = add_participant(args.id, args.group, args.logs, main_manifest=Path(params.experiment.manifest),
                             added_dir=Path(args.added_dir), ingest_cfg=params.ingest, road_cfg=params.road,
                             info=info, runs_file=args.runs, design=params.design, questionnaires=answers,
                             main_questionnaires=params.experiment.questionnaires)
    with_answers = "with answers" if (folder / "questionnaires.csv").is_file() else "without answers (a non-respondent)"
    print(f"added participant {args.id} ({args.group}) {with_answers} -> {folder}")
    if args.no_run:
        print("run `hsc run` (or `dvc repro`) to process it")
        return 0
    ran = run_pipeline(params, args.params)
    print(f"hsc add-participant: re-ran {', '.join(ran) or 'nothing'}")
    return 0
