"""The wheel holds every file the package opens at run time, not only its ``.py`` files.

The wheel is ``$HSC_WHEEL`` (the one ``make test`` built) or, without it, one built here with
``python -m build --wheel``. Checked: every non-Python file under ``pipeline/`` (templates, CSS,
YAML defaults, ``py.typed`` ...), in particular every file the code locates beside itself
(``Path(__file__)``, ``importlib.resources``, jinja2 loaders), is in the wheel with the same
bytes; and the wheel's own code, imported from an unpacked copy, renders its report template.
With ``$HSC_INSTALLED_PYTHON`` (the venv of the installed wheel, made by tests/installed/smoke.sh),
that installed copy finds its template too.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pipeline"
#: how the code finds files of its own (not of the project folder it runs in)
LOCATES = re.compile(r"Path\(\s*(?:\w+\.)?__file__\s*\)|importlib\.resources|importlib_resources|"
                     r"FileSystemLoader|PackageLoader|pkgutil\.get_data|resources\.files")
DATA_SUFFIXES = (".j2", ".jinja", ".html", ".css", ".js", ".yaml", ".yml", ".json", ".csv", ".txt", ".toml", ".typed")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    given = os.environ.get("HSC_WHEEL")
    if given:
        path = Path(given)
        assert path.is_file(), f"HSC_WHEEL={given} is not a file"
        return path
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(out), str(ROOT)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"python -m build --wheel failed (build is in the [test] extra):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    (path,) = out.glob("hsc_pipeline-*.whl")
    return path


@pytest.fixture(scope="module")
def wheel_files(wheel) -> dict[str, bytes]:
    with zipfile.ZipFile(wheel) as zf:
        return {name: zf.read(name) for name in zf.namelist() if name.startswith("pipeline/")}


def _package_data() -> list[Path]:
    """Every file under pipeline/ that is not Python source or bytecode."""
    return sorted(p for p in PACKAGE.rglob("*")
                  if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts)


def _located_files() -> dict[Path, list[Path]]:
    """module -> the package files it names, for each module that locates files beside itself.

    A string literal of such a module that is a file name with a data suffix or a folder beside
    it (``Path(__file__).parent / "templates"``) and exists under pipeline/ is such a file (or
    every file of that folder); literals naming no package file (``params.yaml``, ``dvc.yaml``)
    are the project's files and left out.
    """
    names: dict[str, list[Path]] = {}  # file name -> the package files of that name
    for p in PACKAGE.rglob("*"):
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
            names.setdefault(p.name, []).append(p)
    found: dict[Path, set[Path]] = {}
    for module in sorted(PACKAGE.rglob("*.py")):
        text = module.read_text(encoding="utf-8")
        if not LOCATES.search(text):
            continue
        for node in ast.walk(ast.parse(text)):
            if not (isinstance(node, ast.Constant) and isinstance(node.value, str)) or "\n" in node.value:
                continue
            literal = node.value.strip("/")
            folder = module.parent / literal
            if re.fullmatch(r"[\w-]+(/[\w-]+)*", literal) and folder.is_dir() and not (folder / "__init__.py").exists():
                # a data folder beside the module (a sub-package is code, not data)
                found.setdefault(module, set()).update(f for f in folder.rglob("*") if f.is_file() and f.suffix not in (".py", ".pyc")
                                                       and "__pycache__" not in f.parts)
            elif literal.endswith(DATA_SUFFIXES) and Path(literal).name in names:
                found.setdefault(module, set()).update(names[Path(literal).name])
    return {module: sorted(files) for module, files in found.items() if files}


def _in_wheel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def test_every_non_python_file_of_the_package_is_in_the_wheel(wheel_files):
    data = _package_data()
    assert PACKAGE / "report/templates/report.html.j2" in data and PACKAGE / "py.typed" in data
    missing = [_in_wheel(p) for p in data if _in_wheel(p) not in wheel_files]
    assert not missing, f"package files missing from the wheel (add them to [tool.setuptools.package-data]): {missing}"
    changed = [_in_wheel(p) for p in data if wheel_files[_in_wheel(p)] != p.read_bytes()]
    assert not changed, f"the wheel holds other versions of: {changed}"


def test_every_file_the_code_locates_is_in_the_wheel(wheel_files):
    located = _located_files()
    build = PACKAGE / "report" / "build.py"
    assert PACKAGE / "report/templates/report.html.j2" in located.get(build, []), "the report template is not found by the scan"
    missing = {_in_wheel(m): [_in_wheel(p) for p in files if _in_wheel(p) not in wheel_files] for m, files in located.items()}
    missing = {m: files for m, files in missing.items() if files}
    assert not missing, f"files the code opens are missing from the wheel: {missing}"


def test_the_wheels_own_code_renders_its_template(wheel, tmp_path):
    unpacked = tmp_path / "site"
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(unpacked)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import pipeline; from pathlib import Path; "
            "from pipeline.report.build import GENERIC_TEMPLATE, _environment; "
            "assert Path(pipeline.__file__).is_relative_to(sys.argv[1]), pipeline.__file__; "
            "t = _environment(Path('.'), None).get_template(GENERIC_TEMPLATE); print(t.filename)")
    # -I: neither PYTHONPATH, nor the current folder, nor the checkout's editable install first
    proc = subprocess.run([sys.executable, "-I", "-c", code, str(unpacked)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert Path(proc.stdout.strip()) == unpacked / "pipeline/report/templates/report.html.j2"


@pytest.mark.skipif(not os.environ.get("HSC_INSTALLED_PYTHON"), reason="HSC_INSTALLED_PYTHON not set (make test sets it)")
def test_the_installed_wheel_finds_its_template_outside_the_checkout(tmp_path):
    python = os.environ["HSC_INSTALLED_PYTHON"]
    code = ("import pipeline; from pathlib import Path; from pipeline.report.build import TEMPLATES, GENERIC_TEMPLATE; "
            "print(Path(pipeline.__file__).resolve().parent); print((TEMPLATES / GENERIC_TEMPLATE).is_file())")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([python, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    package, found = proc.stdout.split()
    assert not Path(package).is_relative_to(ROOT) and found == "True", proc.stdout
