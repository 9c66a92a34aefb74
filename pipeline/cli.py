"""The ``hsc`` command: a thin layer over the stage functions.

Each stage registers its sub-command in ``pipeline/<stage>/cli.py`` through a
``register(subparsers)`` function that adds a parser and sets ``handler``; a handler receives
the parsed arguments and the validated :class:`~pipeline.config.Params`. Stage CLI modules
import their heavy dependencies inside the handler so that ``hsc --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from pipeline import __version__
from pipeline.errors import PipelineError

# Order of the sub-commands in ``hsc --help``: the order of the pipeline.
STAGE_CLI_MODULES = [
    "pipeline.synth.cli",
    "pipeline.ingest.cli",
    "pipeline.segment.cli",
    "pipeline.classify.cli",
    "pipeline.hcr.cli",
    "pipeline.metrics.cli",
    "pipeline.stats.cli",
    "pipeline.objective.cli",
    "pipeline.subjective.cli",
    "pipeline.sim.cli",
    "pipeline.sensitivity.cli",
    "pipeline.report.cli",
    "pipeline.workflow.cli",
]


def add_runs_option(parser: argparse.ArgumentParser) -> None:
    """``--runs DIR``, the folder of canonical runs, shared by every stage that reads them."""
    parser.add_argument("--runs", default=None, help="folder of canonical runs (default: ingest.out_dir)")


def runs_folder(args: argparse.Namespace, params) -> str:
    """The folder given by ``--runs``, else the ingest stage's output folder."""
    return args.runs or params.ingest.out_dir


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hsc",
        description="hsc-pipeline: analysis of haptic-shared-control driving-simulator experiments.",
    )
    parser.add_argument("--version", action="version", version=f"hsc-pipeline {__version__}")
    parser.add_argument("--params", default="params.yaml", help="parameter file (default: params.yaml)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in STAGE_CLI_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name == name:
                continue  # stage without a command (yet)
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None, params=None) -> int:
    """Run one ``hsc`` command; returns the exit status.

    0 = done; 2 = an error of the inputs, the parameters or the machine (one line: where, what,
    what to do); 130 / 143 / 129 = stopped by SIGINT / SIGTERM / SIGHUP (the worker pool is
    stopped and unfinished files removed). Called again by ``hsc run`` for each stage with the
    :class:`~pipeline.config.Params` it loaded once (``params``: the file is not read again):
    an inner call reports its own errors but lets a stop signal reach the outermost one.

    A stage command that fails leaves its marker (:mod:`pipeline.workflow.failed`) and one that
    succeeds removes it. Run on its own (as ``dvc repro`` runs it) a stage command fails when
    the params file no longer holds the values of the sections it read: DVC, which records the
    params after the command, would otherwise record values the stage did not use.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 1
    from pipeline.errors import RUNNING_COMMANDS, install_stop_handlers, os_error_text

    outermost = not RUNNING_COMMANDS
    undo = install_stop_handlers() if outermost else (lambda: None)
    RUNNING_COMMANDS.append(args.command)
    status = None
    read_here = params is None and getattr(args, "needs_params", True)  # not imported otherwise: pydantic costs ~0.2 s
    try:
        if read_here:
            from pipeline.config import load_params

            params = load_params(args.params)
        result = args.handler(args, params)
        if read_here:  # params handed over (hsc run): the caller records the values it handed
            _check_params_unchanged(args, params)
        status = int(result or 0)
    except PipelineError as err:
        print(f"hsc {args.command}: error: {err}", file=sys.stderr)
        status = 2
    except OSError as err:
        print(f"hsc {args.command}: error: {os_error_text(err)}", file=sys.stderr)
        status = 2
    except KeyboardInterrupt as err:
        if not outermost:
            if not hasattr(err, "hsc_command"):
                err.hsc_command = args.command  # the stage that was running, for the outer message
            raise
        import signal

        signum = getattr(err, "signum", signal.SIGINT)
        inner = getattr(err, "hsc_command", args.command)
        during = f" during {inner}" if inner != args.command else ""
        print(f"hsc {args.command}: stopped by {signal.Signals(signum).name}{during}: worker processes stopped, "
              f"unfinished files removed; run it again to finish", file=sys.stderr)
        return 128 + signum
    except BaseException:
        _stage_outcome(args, params, ok=False, outermost=outermost)
        raise
    finally:
        RUNNING_COMMANDS.pop()
        undo()
    _stage_outcome(args, params, ok=status == 0, outermost=outermost)
    return status


#: The stage commands (the stage names) when params.yaml cannot be read to assemble the graph.
_STAGE_COMMANDS = ("synth", "ingest", "segment", "classify", "hcr", "metrics", "objective", "subjective",
                   "simulate", "sensitivity", "report")


def _stage(args, params):
    """The stage whose command ``args`` is, else None."""
    if args.command in ("run", "code-stamps"):
        return None
    try:
        from pipeline.workflow.stages import stages_for

        found = {s.name: s for s in stages_for(params)} if params is not None else {}
    except Exception:  # noqa: BLE001 - a broken declaration: the marker still names the command
        found = {}
    return found.get(args.command) or (args.command if args.command in _STAGE_COMMANDS else None)


def _stage_outcome(args, params, ok: bool, outermost: bool) -> None:
    """Leave (failed) or remove (succeeded) the stage's marker; never an error of its own."""
    stage = _stage(args, params)
    if stage is None:
        return
    name = stage if isinstance(stage, str) else stage.name
    try:
        from pipeline.workflow.failed import clear_failed, mark_failed

        if ok:
            clear_failed(name)
        else:
            mark_failed(name, "hsc run" if not outermost else f"hsc {name}, then hsc run (or dvc repro)")
    except Exception as err:  # noqa: BLE001
        print(f"hsc {args.command}: note: the failed-stage marker could not be written: {err}", file=sys.stderr)


def _check_params_unchanged(args, params) -> None:
    """A stage run on its own: the params file must still hold the sections the stage read."""
    stage = _stage(args, params)
    if stage is None or isinstance(stage, str) or not stage.params or params.source is None:
        return
    from pipeline.workflow.record import file_sections, raw_sections, same_params

    if not same_params(file_sections(params.source, stage.params), raw_sections(params, stage.params)):
        raise PipelineError(f"{params.source} changed while the stage ran: its results were computed with the earlier "
                            f"values of {', '.join(stage.params)}", file=params.source,
                            hint="run the stage again (dvc repro / hsc run) so that its record holds the values it used")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
