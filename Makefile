# The two entry points a newcomer needs: `make demo` and `make test`.
# Both build .venv from nothing with the machine's python3.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test

.PHONY: demo test test-slow bench clean

# uv installs what pip would, from the same index, in 19 s against pip's 41 s (venv included,
# this 2-core machine); without uv (no network to fetch it, say) pip does it
INSTALL = $(VENV)/bin/uv pip install --quiet --python $(VENV)/bin/python --compile-bytecode

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet uv || true
	$(INSTALL) -e . || $(VENV)/bin/python -m pip install --quiet -e .
	touch $(STAMP)

# the test tools (pytest, python-control, hypothesis, the notebook runner) on top, which
# `make demo` does not need
$(TEST_STAMP): $(STAMP)
	$(INSTALL) -e '.[test]' || $(VENV)/bin/python -m pip install --quiet -e '.[test]'
	touch $(TEST_STAMP)

demo: $(STAMP)
	$(VENV)/bin/hyde demo --out results/demo

# the fast suite, about 7 minutes on a 2-core machine (1411 tests, 6 min 53 s at ff69199): every unit, regression, robustness and notebook test
# but the end-to-end runs
test: $(TEST_STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python -m pytest -q -m "not slow"

# the end-to-end runs (whole studies, full co-design solves and their certification, the demo): about 5 min on this 2-core machine (16 tests, 5 min 01 s at 2f49538)
test-slow: $(TEST_STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python -m pytest -q -m slow

bench: $(TEST_STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python benchmarks/run_all.py --write-md

clean:
	rm -rf $(VENV) results
