# The two entry points a newcomer needs: `make demo` and `make test`.
# Both build .venv from nothing with the machine's python3.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/hyde demo --out results/demo

test: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python -m pytest -q

bench: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python benchmarks/run_all.py --write-md

clean:
	rm -rf $(VENV) results
