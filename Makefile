# Every target runs inside the project's own virtual environment, created on first use.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv test bench presets compare validate gallery clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	$(PY) -m motionfx warmup
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) benchmarks/bench_green.py
	$(PY) benchmarks/bench_render.py

presets: $(STAMP)
	$(PY) -m motionfx render-all --out out

compare: $(STAMP)
	$(PY) -m motionfx compare-all --out out/compare

validate: $(STAMP)
	$(PY) -m motionfx validate-all --output docs/validation.md

# The README's pictures: one small GIF per preset and the Fig. 8 still.
gallery: $(STAMP)
	$(PY) -m motionfx render-all --out docs/gallery --formats gif --quiet
	$(PY) -m motionfx compare presets/extra/fig8.yaml --still 4 -o docs/fig8.png

clean:
	rm -rf $(VENV) out
