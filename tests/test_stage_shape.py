"""Every stage package has one shape (issue 25): step.py, stage.py with ``run(params, paths)``, cli.py, config.py.

``hsc <stage>`` parses its options into the stage's ``Paths`` and calls ``stage.run``; with no
option given, those paths are the stage's own defaults, so the command and a caller of
``run(params)`` read and write the same files.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from pathlib import Path

import pytest

import pipeline
from pipeline.cli import build_parser
from pipeline.workflow.stages import STAGE_PACKAGES

ROOT = Path(pipeline.__file__).resolve().parent
#: the ``hsc`` command of each stage package (the sim package's stage is ``simulate``)
COMMANDS = {package: ("simulate" if package == "sim" else package) for package in STAGE_PACKAGES}


@pytest.mark.parametrize("package", STAGE_PACKAGES)
def test_stage_package_has_the_four_modules_and_no_other_entry(package):
    files = {p.name for p in (ROOT / package).glob("*.py")}
    assert {"step.py", "stage.py", "cli.py", "config.py"} <= files
    # the former entry names are gone: the work modules are named for what they compute
    assert not files & {"run.py", "build_stage.py", f"{package}.py"}


@pytest.mark.parametrize("package", STAGE_PACKAGES)
def test_stage_run_takes_params_and_paths(package):
    stage = importlib.import_module(f"pipeline.{package}.stage")
    parameters = list(inspect.signature(stage.run).parameters.values())
    assert [p.name for p in parameters[:2]] == ["params", "paths"]
    # everything after the two is a keyword-only override of a CLI option
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in parameters[2:])
    assert dataclasses.is_dataclass(stage.Paths) and stage.Paths.__dataclass_params__.frozen


@pytest.mark.parametrize("package", STAGE_PACKAGES)
def test_cli_without_options_gives_the_stages_default_paths(package):
    cli = importlib.import_module(f"pipeline.{package}.cli")
    stage = importlib.import_module(f"pipeline.{package}.stage")
    args = build_parser().parse_args([COMMANDS[package]])
    assert cli.paths(args) == stage.Paths()
