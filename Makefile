# Two commands do all set-up: `make demo` and `make test`. Both build .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint format clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,cad,vtk,cgns]'
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/quadblock info examples/plate_with_hole.svg
	$(BIN)/quadblock info examples/plate_with_hole.svg --json > out/plate_with_hole.info.json
	$(BIN)/quadblock info examples/plate_with_hole.svg --plot out/plate_with_hole.domain.png
	@echo "demo: wrote out/plate_with_hole.info.json and out/plate_with_hole.domain.png"

test: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/ruff format --check src tests bench
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests bench

format: $(STAMP)
	$(BIN)/ruff format src tests bench
	$(BIN)/ruff check --fix src tests bench

clean:
	rm -rf $(VENV) out build src/*.egg-info .pytest_cache .hypothesis
