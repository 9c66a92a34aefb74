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

# Install with the test extras, then run the test suite on 2 cores.
test: install-test
	$(RUN_ENV) $(PYTHON) -m pytest -n 2 -q

venv:
	@if [ "$(PYTHON)" = ".venv/bin/python" ] && [ ! -x .venv/bin/python ]; then $(SYSTEM_PYTHON) -m venv .venv; fi

install: venv
	$(PYTHON) -m pip install -q -e .

install-test: venv
	$(PYTHON) -m pip install -q -e ".[test,dask]"
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	  || echo "note: chromium could not be installed; the browser test of the report will be skipped"
