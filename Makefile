# ssto-cli: the README's commands. `make demo` runs the main job, `make test` the tests.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test test-slow lint calibration clean help

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | sed -e 's/:.*##/\t/'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

install: $(STAMP)  ## create .venv and install ssto-cli with its test tools

demo: $(STAMP)  ## the main job: validate the paper's case and show its resolved initial state
	$(BIN)/ssto validate configs/paper.yaml

test: $(STAMP)  ## the default test run (small cases; a few minutes on 2 cores)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)  ## also the full-size paper cases
	$(BIN)/python -m pytest -q -m "slow or not slow"

lint: $(STAMP)  ## ruff
	$(BIN)/ruff check ssto_cli tests scripts

calibration: $(STAMP)  ## regenerate the engine calibration table of docs/models.md
	$(BIN)/python scripts/engine_calibration.py --sensitivity --write docs/models.md

clean:  ## remove the virtual environment and caches
	rm -rf $(VENV) .pytest_cache .ruff_cache
