# The two commands of the README. Both install what they need, so they work on a fresh clone.
PYTHON ?= python3

.PHONY: all test install install-test

# Install, then run the whole pipeline on the bundled data (synthetic logs + real questionnaires).
all: install
	hsc run

# Install with the test extras, then run the test suite on 2 cores.
test: install-test
	$(PYTHON) -m pytest -n 2 -q

install:
	$(PYTHON) -m pip install -q -e .

install-test:
	$(PYTHON) -m pip install -q -e ".[test,dask]"
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	  || echo "note: chromium could not be installed; the browser test of the report will be skipped"
