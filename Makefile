# PacingLab: `make run` is the quick start, `make test` the whole suite.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test check lint format browser bench bench-api fuzz clean

install: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --require-hashes -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pacinglab.solver.warmup
	touch $(STAMP)

# The web service on the embedded SQLite database in ./data (PACINGLAB_DATA_DIR): migrate,
# add the demo coach, athlete and course (the coach's password is printed on the first run),
# then serve http://$(HOST):$(PORT) until Ctrl-C.
HOST ?= 127.0.0.1
PORT ?= 8000

run: install
	$(BIN)/pacinglab db upgrade
	$(BIN)/pacinglab seed
	@echo ""
	@echo "Open http://$(HOST):$(PORT) and sign in as the demo coach above; the API is described at"
	@echo "http://$(HOST):$(PORT)/docs. A token for scripts and curl:"
	@echo "  $(BIN)/pacinglab tokens create --email coach@demo.pacinglab.org"
	@echo ""
	$(BIN)/pacinglab serve --host $(HOST) --port $(PORT)

# Lint and format, then the copy check: no block of 10 or more lines repeated in the service's
# Python or JavaScript but the ones tools/copies.py allows, each with its reason.
lint: install
	$(BIN)/ruff check backend tests benchmarks migrations tools
	$(BIN)/ruff format --check backend tests benchmarks migrations tools
	$(BIN)/python tools/copies.py

format: install
	$(BIN)/ruff format backend tests benchmarks migrations tools
	$(BIN)/ruff check --fix backend tests benchmarks migrations tools

# Debian's Chromium for the browser tests (tests/browser), installed where it is missing; as
# root with apt-get only: elsewhere the browser tests skip and say why.
browser:
	@command -v chromium >/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null \
	  && apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } \
	  || echo "no Chromium could be installed: the browser tests will skip"

test: lint browser
	$(BIN)/python -m pytest -q

# The quick loop while working: lint (with the copy check), then every test not marked slow
# (tests/conftest.py says which: the browser, fault and fuzz tests, the NLP reference, the
# wheel install, real servers, real files, the solver's accuracy sweeps, whole-ride analyses,
# fresh interpreters and the PostgreSQL runs), on every core (pytest-xdist, a module per
# worker), with its time.
check: lint
	@start=$$(date +%s); $(BIN)/python -m pytest -q -m "not slow" -n auto --dist loadfile; \
	  status=$$?; echo "make check: $$(( $$(date +%s) - start )) s"; exit $$status

bench: install
	$(BIN)/python benchmarks/bench_readers.py
	$(BIN)/python benchmarks/bench_course_import.py
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_solver.py
	$(BIN)/python benchmarks/calibration_accuracy.py

bench-api: install
	$(BIN)/python benchmarks/bench_api.py
	$(BIN)/python benchmarks/bench_login.py
	$(BIN)/python benchmarks/bench_upload_memory.py

# The readers on randomly damaged files for FUZZ_SECONDS (the test suite's run is shorter).
FUZZ_SECONDS ?= 240
fuzz: install
	$(BIN)/python benchmarks/fuzz_readers.py --seconds $(FUZZ_SECONDS)

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
