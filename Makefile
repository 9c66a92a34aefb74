# The two commands of the README. Both install what they need, so they work on a fresh clone.
# Where the system Python refuses `pip install` (PEP 668: an EXTERNALLY-MANAGED marker) and no
# virtual environment is active, they create and use a project venv in .venv.
SYSTEM_PYTHON ?= python3
EXTERNALLY_MANAGED := $(shell $(SYSTEM_PYTHON) -c 'import os, sys, sysconfig; print("yes" if sys.prefix == sys.base_prefix and os.path.exists(os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")) else "")')
ifeq ($(EXTERNALLY_MANAGED),yes)
PYTHON ?= .venv/bin/python
# the tests call `hsc` and `dvc`: the venv's, first on PATH
RUN_ENV := PATH="$(CURDIR)/.venv/bin:$$PATH"
else
PYTHON ?= $(SYSTEM_PYTHON)
RUN_ENV :=
endif

.PHONY: all test install install-test venv

# Install, then run the whole pipeline on the bundled data (synthetic logs + real questionnaires).
all: install
	$(RUN_ENV) $(PYTHON) -m pipeline.cli run

# Install with the test extras; build the wheel and sdist (dist/), install the wheel alone in a
# fresh venv outside the checkout and run `hsc init` + a tiny synthetic experiment + `hsc run` +
# `hsc report` there (tests/installed/smoke.sh); then run the test suite on 2 cores, with that
# venv's python as HSC_INSTALLED_PYTHON and the wheel as HSC_WHEEL. The venv is removed after.
test: install-test
	rm -rf dist && $(RUN_ENV) $(PYTHON) -m build --outdir dist .
	@work=$$(mktemp -d "$${TMPDIR:-/tmp}/hsc-wheel.XXXXXX") && wheel=$$(ls "$(CURDIR)"/dist/*.whl) && status=0 && \
	  { PYTHON="$(PYTHON)" tests/installed/smoke.sh "$$wheel" "$$work" && \
	    $(RUN_ENV) HSC_INSTALLED_PYTHON="$$work/venv/bin/python" HSC_WHEEL="$$wheel" $(PYTHON) -m pytest -n 2 --dist loadgroup -q; } || status=$$?; \
	  rm -rf "$$work"; exit $$status

venv:
	@if [ "$(PYTHON)" = ".venv/bin/python" ] && [ ! -x .venv/bin/python ]; then $(SYSTEM_PYTHON) -m venv .venv; fi

install: venv
	$(PYTHON) -m pip install -q -e .

install-test: venv
	$(PYTHON) -m pip install -q -e ".[test,dask]"
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	  || echo "note: chromium could not be installed; the browser test of the report will be skipped"
