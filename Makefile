# Every target runs inside the project's own virtual environment, created on first use.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv test bench presets compare validate clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) benchmarks/bench_green.py

presets: $(STAMP)
	$(PY) -m motionfx render-all --out out

compare: $(STAMP)
	$(PY) -m motionfx compare-all --out out/compare

validate: $(STAMP)
	$(PY) -m motionfx validate-all --output docs/validation.md

clean:
	rm -rf $(VENV) out
