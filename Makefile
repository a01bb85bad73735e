# Two set-up commands (see README): `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
DEMO_OUT ?= demo-out
# Property-test budget: dev (quick loop) or ci (10,000 examples; what .ci/run asks for).
HYPOTHESIS_PROFILE ?= dev
# Test processes (pytest-xdist): one per core keeps `make test` a quick loop on 2 cores.
TEST_WORKERS ?= auto
# Tests marked slow (end-to-end studies, large property runs) run in the ci profile only.
TEST_SELECT ?= $(if $(filter ci,$(HYPOTHESIS_PROFILE)),,-m "not slow")

.PHONY: demo test lint bench bench-coverage bench-real docs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/excit optimize --out $(DEMO_OUT)

# Bytecode written even where PYTHONDONTWRITEBYTECODE is set: without it every test process and
# every command the tests start compiles excit_cli again, and pytest rewrites every test
# module's asserts again, on each run (__pycache__ is ignored by git).
test: $(STAMP)
	PYTHONDONTWRITEBYTECODE= EXCIT_HYPOTHESIS_PROFILE=$(HYPOTHESIS_PROFILE) $(BIN)/python -m pytest -n $(TEST_WORKERS) $(TEST_SELECT)

lint: $(STAMP)
	$(BIN)/ruff check excit_cli tests
	$(BIN)/ruff format --check excit_cli tests
	$(BIN)/mypy
	$(BIN)/lint-imports

bench: $(STAMP)
	$(BIN)/python -m excit_cli.benchmarks.speed
	$(BIN)/python -m excit_cli.benchmarks.startup

# Does the stated std cover the error? Simulated field logs with a known truth (tens of
# minutes; docs/files.md, "Uncertainty"). COVERAGE_SEEDS runs per scenario.
COVERAGE_SEEDS ?= 60
COVERAGE_OUT ?= coverage-out
bench-coverage: $(STAMP)
	$(BIN)/python -m excit_cli.benchmarks.coverage --seeds $(COVERAGE_SEEDS) --out $(COVERAGE_OUT)

# Public real-robot data (docs/files.md, "Real data"): DATA = local copies of the data sets'
# repositories, or a folder of them; nothing is downloaded, and without DATA it only says so.
REAL_OUT ?= real-data-out
IDENTIFY_ARGS ?=
bench-real: $(STAMP)
	@if [ -z "$(DATA)" ]; then \
		echo "bench-real: skipped, no DATA=DIR (local copies of the data sets' repositories)"; \
	else \
		$(BIN)/python -m excit_cli.benchmarks.real_data --source "$(DATA)" --out "$(REAL_OUT)" \
			--identify-args "$(IDENTIFY_ARGS)"; \
	fi

# The manual (docs/*.md, and docs/api.md from the docstrings) as a site in
# site/ (mkdocs --strict: links and docstrings checked; CI builds it).
docs: $(STAMP)
	$(BIN)/python -m pip install -q -e '.[docs]'
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

clean:
	rm -rf $(VENV) $(DEMO_OUT) site .pytest_cache .mypy_cache .ruff_cache
