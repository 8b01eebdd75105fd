# auvlab — the two commands of the README, plus helpers.
#   make test      create .venv, install auvlab with its [dev] extra (pinned), run the whole test suite
#   make test-robust  all 1000 randomized closed loops (CI runs it after make test)
#   make paper     create .venv, install auvlab alone (pinned), reproduce the paper into results/
#   make grade EX=ex01   grade one exercise (score table with feedback)
#   make test-latest     the same test suite in .venv-latest, with the newest releases (drift check)
#   make constraints     recompile requirements/constraints.txt from pyproject.toml (uv pip compile)
# "Pinned": every install goes through -c requirements/constraints.txt (every student gets the same
# versions); pyproject.toml keeps the lower bounds for library users.
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
BASE_STAMP := $(VENV)/.installed-base
CONSTRAINTS ?= requirements/constraints.txt
PIN     := $(if $(CONSTRAINTS),-c $(CONSTRAINTS))
VENV_LATEST ?= .venv-latest
VENV_TOOLS ?= .venv-tools
UV_VERSION ?= 0.13.15
SUITE   := tests auvlab notebooks --nbval --nbval-current-env --nbval-sanitize-with notebooks/nbval_sanitize.cfg

.PHONY: all install install-base test test-robust test-latest paper grade notebooks bench lint \
	format constraints constraints-upgrade clean

all: test

$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e ".[dev]" $(PIN)
	touch $(STAMP) $(BASE_STAMP)

# make paper needs auvlab alone: a venv that already has the [dev] install counts.
$(BASE_STAMP): pyproject.toml $(CONSTRAINTS)
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e . $(PIN)
	touch $(BASE_STAMP)

install: $(STAMP)

install-base: $(BASE_STAMP)

lint: $(STAMP)
	$(BIN)/ruff check auvlab tests exercises benchmarks scripts
	$(BIN)/ruff format --check auvlab tests benchmarks scripts
	$(BIN)/python scripts/check_layers.py auvlab
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format auvlab tests benchmarks scripts
	$(BIN)/ruff check --fix auvlab tests exercises benchmarks scripts

test: $(STAMP) lint
	MPLBACKEND=Agg $(BIN)/python -m pytest $(SUITE)

# The same suite against the newest releases that pyproject.toml allows (no constraints), in a
# separate venv, upgraded on every run: version drift shows up here, by name, not in CI.
test-latest:
	test -x $(VENV_LATEST)/bin/python || $(PY) -m venv $(VENV_LATEST)
	$(VENV_LATEST)/bin/python -m pip install --upgrade pip
	$(VENV_LATEST)/bin/python -m pip install --upgrade --upgrade-strategy eager -e ".[dev]"
	$(VENV_LATEST)/bin/python scripts/version_drift.py $(CONSTRAINTS)
	MPLBACKEND=Agg $(VENV_LATEST)/bin/python -m pytest $(SUITE)

test-robust: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest tests/test_robustness.py --robust-full -q

# the issue's 300 s offset-free runs (minutes): skipped by make test
test-slow: $(STAMP)
	AUVLAB_SLOW=1 MPLBACKEND=Agg $(BIN)/python -m pytest tests/test_cli_offset_free.py -q
	AUVLAB_SLOW=1 MPLBACKEND=Agg $(BIN)/python -m pytest tests/test_design_tuned.py tests/test_design_compare.py -q
	AUVLAB_SLOW=1 MPLBACKEND=Agg $(BIN)/python -m pytest tests/test_ex11_key.py -q

paper: $(BASE_STAMP)
	MPLBACKEND=Agg $(BIN)/auvlab paper --out results

grade: $(BASE_STAMP)
	@test -n "$(EX)" || { echo "usage: make grade EX=ex01  (an exercise name or number)"; exit 2; }
	$(BIN)/auvlab grade $(EX)

notebooks: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python scripts/execute_notebooks.py $(NB)

# code lines of auvlab/ per module (no docstrings, comments, blanks); make loc BASE=4781bc6 compares
# (SCOPE=1: old modules -> their successors, one number for the code that existed at BASE)
.PHONY: loc
loc:
	$(PY) scripts/count_loc.py auvlab $(if $(BASE),--base $(BASE)) $(if $(SCOPE),--scope)

bench: $(STAMP)
	$(BIN)/python -m pip install -q -e ".[dev,bench]" $(PIN)
	$(BIN)/python benchmarks/run_all.py
	$(BIN)/python benchmarks/bench_after_failure.py
	$(BIN)/python benchmarks/bench_screening.py
	$(BIN)/python benchmarks/bench_newton.py
	$(BIN)/python benchmarks/bench_two_sided.py
	$(BIN)/python benchmarks/bench_shift.py
	$(BIN)/python benchmarks/bench_robust.py

# Base + every extra, resolved for every platform and Python >= 3.10 (one pin per Python version
# where a package needs it), so the output does not depend on this machine. Existing pins are kept
# unless pyproject.toml needs a change; constraints-upgrade moves every pin to the newest release.
constraints:
	test -x $(VENV_TOOLS)/bin/uv || { $(PY) -m venv $(VENV_TOOLS) && \
	    $(VENV_TOOLS)/bin/python -m pip install "uv==$(UV_VERSION)"; }
	$(VENV_TOOLS)/bin/uv pip compile pyproject.toml --all-extras --universal --python-version 3.10 \
	    --custom-compile-command "make constraints" -o requirements/constraints.txt $(UV_FLAGS)

constraints-upgrade:
	$(MAKE) constraints UV_FLAGS=--upgrade

clean:
	rm -rf $(VENV) $(VENV_LATEST) $(VENV_TOOLS) results build *.egg-info

# --- the course website and the browser tests ------------------------------------------------------
#   make site          build the static site into site/ (Sphinx + MyST-NB; notebooks are not executed)
#   make test-browser  site/ and JupyterLab checked in headless Chromium (/usr/bin/chromium)
SITE_STAMP := $(VENV)/.site-installed

.PHONY: site test-browser

$(SITE_STAMP): $(STAMP)
	$(BIN)/python -m pip install -e ".[dev,site]" $(PIN)
	touch $(SITE_STAMP)

site: $(SITE_STAMP)
	rm -rf site build/site
	$(BIN)/sphinx-build -b html -c site_src -W --keep-going -q -d build/site/doctrees . build/site/html
	mv build/site/html site

test-browser: $(SITE_STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest tests/browser -m browser -v
