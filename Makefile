# PacingLab: `make run` is the quick start, `make test` the whole suite.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint format bench clean

install: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --require-hashes -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

run: install
	@echo ""
	@echo "$$($(BIN)/pacinglab --version) is installed in $(VENV)."
	@echo "Try it:"
	@echo "  $(BIN)/pacinglab --help"
	@echo "  $(BIN)/pacinglab info RIDE.fit"
	@echo "  $(BIN)/pacinglab fit 3mt THREE_MINUTE_TEST.fit --json"
	@echo "  $(BIN)/pacinglab fit recovery INTERVAL1.fit INTERVAL2.fit --cp-w 242 --awc-j 7841"
	@echo "  $(BIN)/pacinglab wbal RIDE.fit --athlete athlete.json --model paper"
	@echo "  $(BIN)/pacinglab fit curve RIDE1.fit RIDE2.fit"

lint: install
	$(BIN)/ruff check backend tests benchmarks
	$(BIN)/ruff format --check backend tests benchmarks

format: install
	$(BIN)/ruff format backend tests benchmarks
	$(BIN)/ruff check --fix backend tests benchmarks

test: lint
	$(BIN)/python -m pytest -q

bench: install
	$(BIN)/python benchmarks/bench_readers.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
