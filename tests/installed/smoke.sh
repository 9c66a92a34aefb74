#!/usr/bin/env bash
# The package as users install it: the wheel alone in a fresh venv outside the checkout, then
# `hsc init`, a tiny generated (SYNTHETIC) experiment, `hsc run` to a report and `hsc report` again.
#
# usage: tests/installed/smoke.sh WHEEL [WORKDIR]
#   WHEEL    the built wheel (dist/hsc_pipeline-*.whl, `python -m build`)
#   WORKDIR  an empty folder outside the checkout for the venv and the project (default: a new
#            mktemp folder); the venv's python is WORKDIR/venv/bin/python (the Makefile passes it
#            on to pytest as HSC_INSTALLED_PYTHON)
#   PYTHON   the interpreter that makes the venv (default python3)
# pip's cache is used as usual, so after the first run the venv installs without downloading.
set -euo pipefail

log() { echo "smoke: $*"; }
fail() { echo "smoke: FAILED: $*" >&2; exit 1; }

[ $# -ge 1 ] || fail "usage: $0 WHEEL [WORKDIR]"
here=$(cd "$(dirname "$0")" && pwd)
checkout=$(cd "$here/../.." && pwd)
wheel=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
[ -f "$wheel" ] || fail "no wheel at $1"
work=${2:-$(mktemp -d "${TMPDIR:-/tmp}/hsc-wheel.XXXXXX")}
mkdir -p "$work"
work=$(cd "$work" && pwd)
case "$work/" in "$checkout"/*) fail "$work is inside the checkout $checkout";; esac
unset PYTHONPATH PYTHONHOME HSC_CACHE_DIR
export HSC_PROGRESS=0 PIP_DISABLE_PIP_VERSION_CHECK=1
start=$SECONDS

log "making a fresh venv in $work/venv"
"${PYTHON:-python3}" -m venv "$work/venv"
py="$work/venv/bin/python"
hsc="$work/venv/bin/hsc"
"$py" -m pip install -q "$wheel"
where=$(cd "$work" && "$py" -c 'import importlib.metadata as m, pathlib, pipeline; print(m.version("hsc-pipeline"), pathlib.Path(pipeline.__file__).parent)')
case "$where" in *" $work/venv/"*) ;; *) fail "pipeline imported from elsewhere: $where";; esac
log "wheel installed: $(basename "$wheel") -> $work/venv (hsc-pipeline ${where% *}, package at ${where#* }) in $((SECONDS - start)) s"
missing=$(cd "$work" && "$py" -c 'import importlib.util as u; print(" ".join(m for m in ("dvc", "h5py", "dask") if u.find_spec(m)))')
[ -z "$missing" ] || log "note: optional packages present in the venv: $missing"

cd "$work"
"$hsc" init lab
"$py" "$here/tiny_experiment.py" lab
cd lab
t0=$SECONDS
"$hsc" run
report="$work/lab/reports/index.html"
[ -s "$report" ] || fail "hsc run made no $report"
grep -q "SYNTHETIC smoke test" "$report" || fail "$report lacks the report title"
log "report built from the installed wheel: $report ($(wc -c < "$report") bytes) by hsc run in $((SECONDS - t0)) s"

rm "$report"
"$hsc" report
[ -s "$report" ] || fail "hsc report made no $report"
log "hsc report again from the installed wheel: $report ($(wc -c < "$report") bytes)"
log "done in $((SECONDS - start)) s; HSC_INSTALLED_PYTHON=$py"
