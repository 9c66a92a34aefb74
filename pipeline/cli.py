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


def main(argv: list[str] | None = None) -> int:
    """Run one ``hsc`` command; returns the exit status.

    0 = done; 2 = an error of the inputs, the parameters or the machine (one line: where, what,
    what to do); 130 / 143 / 129 = stopped by SIGINT / SIGTERM / SIGHUP (the worker pool is
    stopped and unfinished files removed). Called again by ``hsc run`` for each stage: an
    inner call reports its own errors but lets a stop signal reach the outermost one.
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
    try:
        params = None
        if getattr(args, "needs_params", True):  # not imported otherwise: pydantic costs ~0.2 s (a no-op `hsc run`)
            from pipeline.config import load_params

            params = load_params(args.params)
        result = args.handler(args, params)
    except PipelineError as err:
        print(f"hsc {args.command}: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"hsc {args.command}: error: {os_error_text(err)}", file=sys.stderr)
        return 2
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
    finally:
        RUNNING_COMMANDS.pop()
        undo()
    return int(result or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
