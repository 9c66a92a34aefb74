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
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 1
    try:
        from pipeline.config import load_params

        params = load_params(args.params) if getattr(args, "needs_params", True) else None
        result = args.handler(args, params)
    except PipelineError as err:
        print(f"hsc {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hsc {args.command}: interrupted; no partial output was kept", file=sys.stderr)
        return 130
    return int(result or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
