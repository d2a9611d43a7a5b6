# ssto-cli: the README's commands. `make demo` runs the main job (a short `make paper`),
# `make test` the tests, `make check` the static checks (CI runs both).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test test-slow lint check calibration paper sweep-qmax sweep-heating sweep-gains montecarlo clean help

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | sed -e 's/:.*##/\t/'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	$(BIN)/python -m compileall -q ssto_cli
	@touch $(STAMP)

# An editable install compiles nothing, and where PYTHONDONTWRITEBYTECODE is set no import
# writes the bytecode either: every command would compile the package again (about 0.1 s for
# `ssto_cli.ocp` alone, docs/benchmarks.md). compileall writes it, as a wheel's install does;
# it skips the files whose bytecode is current.
install: $(STAMP)  ## create .venv and install ssto-cli with its test tools (and its bytecode)
	$(BIN)/python -m compileall -q ssto_cli

demo: $(STAMP)  ## the main job, short: the paper's optimum and its constraint tracker compared, into runs/demo (~45 s, and ~40 s for the optima of the two other constraint sets)
	@mkdir -p runs/demo/constraint-sets
	$(BIN)/ssto validate configs/paper.yaml --quiet
	$(BIN)/ssto optimize configs/paper-qaQ.yaml --out runs/demo/optimize-paper-qaQ.h5 --quiet
	$(BIN)/ssto guide configs/paper-tracker.yaml --out runs/demo/guide-paper-tracker.h5 --quiet
	$(BIN)/ssto compare runs/demo/optimize-paper-qaQ.h5 runs/demo/guide-paper-tracker.h5 \
		--plot runs/demo/figures
	$(BIN)/ssto optimize configs/paper-qa.yaml --out runs/demo/optimize-paper-qa.h5 --quiet
	$(BIN)/ssto optimize configs/paper-q.yaml --out runs/demo/optimize-paper-q.h5 --quiet
	$(BIN)/ssto compare runs/demo/optimize-paper-qaQ.h5 runs/demo/optimize-paper-qa.h5 \
		runs/demo/optimize-paper-q.h5 --plot runs/demo/constraint-sets \
		--json > runs/demo/constraint-sets/comparison.json  # Fig. 2: the three constraint sets

TEST_JOBS ?= 2

test: $(STAMP)  ## the default test run (small cases) on TEST_JOBS pytest-xdist workers (docs/benchmarks.md; `pytest -p no:xdist` runs it serially)
	$(BIN)/python -m pytest -q -n $(TEST_JOBS)

test-slow: $(STAMP)  ## also the full-size paper cases
	$(BIN)/python -m pytest -q -n $(TEST_JOBS) -m "slow or not slow"

lint: $(STAMP)  ## ruff
	$(BIN)/ruff check ssto_cli tests scripts benchmarks

check: lint  ## ruff, mypy (pydantic plugin) and the import contracts of pyproject.toml
	$(BIN)/mypy
	$(BIN)/lint-imports

calibration: $(STAMP)  ## regenerate the engine calibration table of docs/models.md
	$(BIN)/python scripts/engine_calibration.py --sensitivity --write docs/models.md

# The paper's comparison: the three constraint sets optimized, the first-order reduced
# solution, the guided flights of Figs. 4-6 and the tracker flown on to orbit, then one table
# and the figures. The optimum with
# all limits comes first: the table's fuel differences are from it. Results are files with
# their case files, the vehicle file and the package's code as prerequisites: a second
# `make paper` reruns the cases whose file changed, and all of them after a code change.
PAPER := runs/paper
VEHICLE := configs/vehicles/winged-cone.yaml
CODE := $(wildcard ssto_cli/*.py ssto_cli/*/*.py ssto_cli/*/*/*.py)
PAPER_RESULTS := $(PAPER)/optimize-paper-qaQ.h5 $(PAPER)/optimize-paper-q.h5 \
	$(PAPER)/optimize-paper-qa.h5 $(PAPER)/reduce1-paper-qaQ.h5 \
	$(PAPER)/guide-paper-guide-zeroth-low.h5 $(PAPER)/guide-paper-guide-zeroth-high.h5 \
	$(PAPER)/guide-paper-guide-first-low.h5 $(PAPER)/guide-paper-tracker.h5 \
	$(PAPER)/guide-paper-tracker-high.h5 $(PAPER)/guide-paper-tracker-orbit.h5

paper: $(PAPER_RESULTS)  ## the paper's comparison into runs/paper: optimize, reduce, guide, compare and figures (~2 min)
	$(BIN)/ssto compare $(PAPER_RESULTS) --plot $(PAPER)/figures

$(PAPER)/optimize-%.h5: configs/%.yaml $(VEHICLE) $(CODE) | $(STAMP)
	@mkdir -p $(PAPER)
	$(BIN)/ssto optimize $< --out $@ --quiet

$(PAPER)/reduce1-%.h5: configs/%.yaml $(VEHICLE) $(CODE) | $(STAMP)
	@mkdir -p $(PAPER)
	$(BIN)/ssto reduce $< --order 1 --out $@ --quiet

$(PAPER)/guide-%.h5: configs/%.yaml $(VEHICLE) $(CODE) | $(STAMP)
	@mkdir -p $(PAPER)
	$(BIN)/ssto guide $< --out $@ --quiet

JOBS ?= 2

sweep-qmax: $(STAMP)  ## optimize the paper's case for q_max 1500-2500 lbf/ft^2 (5 cases, ~2 min)
	$(BIN)/ssto sweep configs/sweeps/qmax.yaml --jobs $(JOBS) --out runs/sweep-qmax

sweep-heating: $(STAMP)  ## optimize the paper's case for Q_max 300-500 BTU/ft^2/s (5 cases)
	$(BIN)/ssto sweep configs/sweeps/heating.yaml --jobs $(JOBS) --out runs/sweep-heating

sweep-gains: $(STAMP)  ## guided flights (Fig. 4 case) for q-controller omega_n 0.103-1.03 rad/s (3 cases, ~20 s)
	$(BIN)/ssto sweep configs/sweeps/gains.yaml --jobs $(JOBS) --out runs/sweep-gains
	$(BIN)/ssto compare $$($(BIN)/python -c "import csv; print(' '.join('runs/sweep-gains/' \
		+ r['result'] for r in csv.DictReader(open('runs/sweep-gains/summary.csv')) \
		if r['result']))") --plot runs/sweep-gains/figures  # in the swept order

MC_RUNS ?= 200
MC_CASE ?= paper-tracker

montecarlo: $(STAMP)  ## a 200-flight dispersion campaign of the paper's tracker into runs/montecarlo/paper-tracker (MC_CASE=paper-composite for the composite law; a few minutes on 2 jobs; a rerun resumes)
	$(BIN)/ssto montecarlo configs/montecarlo/$(MC_CASE).yaml --runs $(MC_RUNS) --seed 0 \
		--jobs $(JOBS) --out runs/montecarlo/$(MC_CASE) --plot runs/montecarlo/$(MC_CASE)/figures

clean:  ## remove the virtual environment and caches
	rm -rf $(VENV) .pytest_cache .ruff_cache
