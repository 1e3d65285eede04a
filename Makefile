# Every target runs inside the project's own virtual environment, created on first use.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# The augment extra (motionfx.augment, tests/test_augment.py) without the opencv-python-headless
# it names, which would replace opencv-contrib-python-headless's cv2: albumentations and albucore
# with --no-deps, then the rest of what they require (albumentations 2.0.8's metadata).
ALBUMENTATIONS      := 'albumentations==2.0.8' 'albucore==0.0.24'
ALBUMENTATIONS_DEPS := 'pydantic>=2.9.2' 'stringzilla>=3.10.4' 'simsimd>=5.9.2'

.PHONY: venv test bench presets compare validate gallery figures clean install uninstall

venv: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,studio]'
	$(PY) -m pip install --quiet --no-deps $(ALBUMENTATIONS)
	$(PY) -m pip install --quiet $(ALBUMENTATIONS_DEPS)
	$(PY) -m motionfx warmup
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

# The long end-to-end files that make test leaves out (tests/conftest.py, LONG_FILES): Dask
# clusters, signals to real renders, cold compiles. CI runs them.
.PHONY: test-long
test-long: $(STAMP)
	MOTIONFX_LONG_TESTS=1 $(PY) -m pytest -q tests/test_hostile2.py tests/test_hostile3.py \
		tests/test_chunked.py tests/test_batch.py tests/test_dataset.py

# ruff and mypy as configured in pyproject.toml (installs the lint extra on first use).
.PHONY: lint
lint: $(STAMP)
	$(VENV)/bin/ruff --version >/dev/null 2>&1 && $(VENV)/bin/mypy --version >/dev/null 2>&1 \
		|| $(PY) -m pip install --quiet -e '.[lint]'
	$(VENV)/bin/ruff check motionfx tests benchmarks docs
	$(VENV)/bin/ruff format --check motionfx tests benchmarks docs
	$(VENV)/bin/mypy motionfx

# The long end-to-end checks of motion capture and motion maps (issue 25): 64-frame clips
# rendered from known camera paths, captured back (tests/test_capture.py).
.PHONY: test-capture
test-capture: $(STAMP)
	MOTIONFX_LONG_TESTS=1 $(PY) -m pytest -q tests/test_capture.py

# Camera moves (issue 21): the long physics checks, and docs/camera.md's table and picture rebuilt (camera-docs).
.PHONY: test-camera camera-docs
test-camera: $(STAMP)
	MOTIONFX_LONG_TESTS=1 $(PY) -m pytest -q tests/test_camera.py

camera-docs: $(STAMP)
	$(PY) docs/make_camera.py

# Plays the rendered .mp4/.webm/.gif (and controls) in headless Chromium: tests/browser/;
# then drives motionfx studio in it with Playwright (installed on first use; the system's
# Chromium, no browser download).
.PHONY: test-browser
test-browser: $(STAMP)
	$(PY) tests/browser/run_check.py
	$(PY) -c "import playwright" 2>/dev/null || $(PY) -m pip install --quiet 'playwright>=1.40'
	$(PY) tests/browser/studio_check.py

# The kernels compiled again for the baseline x86-64 (no AVX, no FMA) give this machine's bytes,
# and the estimators move within the stated bound on OpenCV's scalar path
# (tests/test_reproducible.py; minutes, as every kernel is compiled once more).
.PHONY: test-cpu
test-cpu: $(STAMP)
	MOTIONFX_CPU_CHECK=1 $(PY) -m pytest -q tests/test_reproducible.py

# Jupyter (nbclient running a notebook) and MoviePy v2: tests/integrations/ (issue 24); installs
# the integrations extra on first use.
.PHONY: test-integrations
test-integrations: $(STAMP)
	$(PY) -c 'import nbclient, nbformat, ipykernel, moviepy' 2>/dev/null \
		|| $(PY) -m pip install --quiet -e '.[integrations]'
	$(PY) -m pytest -q -o addopts=-ra tests/integrations

bench: $(STAMP)
	$(PY) benchmarks/bench_green.py
	$(PY) benchmarks/bench_affine.py
	$(PY) benchmarks/bench_oversample.py
	$(PY) benchmarks/bench_render.py
	$(PY) benchmarks/bench_formats.py
	$(PY) benchmarks/bench_batch.py
	$(PY) benchmarks/bench_chunked.py
	$(PY) benchmarks/bench_camera.py
	$(PY) benchmarks/bench_warp.py
	$(PY) benchmarks/bench_e2e.py
	$(PY) -c "import playwright" 2>/dev/null || $(PY) -m pip install --quiet 'playwright>=1.40'
	$(PY) benchmarks/bench_studio.py

presets: $(STAMP)
	$(PY) -m motionfx render-all --out out

compare: $(STAMP)
	$(PY) -m motionfx compare-all --out out/compare

validate: $(STAMP)
	$(PY) -m motionfx validate-all --output docs/validation.md

# The README's pictures: one small GIF per preset and the Fig. 8 still.
gallery: $(STAMP)
	$(PY) -m motionfx render-all --out docs/gallery --formats gif --quiet
	$(PY) -m motionfx compare fig8 --still 4 -o docs/fig8.png
	for p in ken-burns dolly-in pan-across dutch-push; do \
		$(PY) -m motionfx -q render $$p --size 160x90 -o docs/gallery/$$p.gif || exit 1; done

# docs/paper.md and docs/paper/*.png: the paper's figures and tables (needs the docs extra).
figures: $(STAMP)
	$(PY) -c "import matplotlib" 2>/dev/null || $(PY) -m pip install --quiet -e '.[docs]'
	$(PY) docs/make_figures.py
	$(PY) docs/make_aliasing_figure.py
	$(PY) docs/make_border_figure.py

# docs/capture.png: the README's picture of motion capture (needs the docs extra).
.PHONY: capture-figure
capture-figure: $(STAMP)
	$(PY) -c "import matplotlib" 2>/dev/null || $(PY) -m pip install --quiet -e '.[docs]'
	$(PY) docs/make_capture_figure.py

clean:
	rm -rf $(VENV) out build motionfx.egg-info

# A user install, as pipx makes one: motionfx in its own environment under $(PREFIX)/share,
# the command linked into $(PREFIX)/bin (~/.local/bin by default; it must be on PATH).
PREFIX ?= $(HOME)/.local
APP    := $(PREFIX)/share/motionfx

install:
	@test -n "$(PREFIX)" || { echo "make install: PREFIX is empty" >&2; exit 2; }
	rm -rf $(APP) build
	$(PYTHON) -m venv $(APP)
	$(APP)/bin/python -m pip install --quiet .
	mkdir -p $(PREFIX)/bin
	ln -sf $(APP)/bin/motionfx $(PREFIX)/bin/motionfx
	@echo "installed $(PREFIX)/bin/motionfx ($$($(PREFIX)/bin/motionfx --version))"

uninstall:
	rm -rf $(APP)
	rm -f $(PREFIX)/bin/motionfx
