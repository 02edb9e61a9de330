# Quickstart: `make demo` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: install demo test test-all lint bench clean

# Create the venv and install the package (editable) with every extra. torch==2.13.0
# first: it is the CPU build (a plain `torch` requirement could pull a CUDA build of
# several GB). A venv made before the render extra moved to pygame-ce holds both pygame
# and pygame-ce, whose files overwrite each other: drop pygame, reinstall pygame-ce.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[rl,rllib,marl,render,games,highway,dev]'
	if $(BIN)/python -m pip show --quiet pygame 2>/dev/null; then \
	    $(BIN)/python -m pip uninstall --quiet --yes pygame && \
	    $(BIN)/python -m pip install --quiet --force-reinstall --no-deps pygame-ce; fi
	touch $(STAMP)

install: $(STAMP)

demo: install
	$(BIN)/gtp-udrive demo

# The default suite on every core (pytest-xdist; the tests share no files or state; each
# file on one worker, so a module fixture such as the wheel is built once), about
# 5 min on 2 cores; TEST_WORKERS=0 runs it in this process.
TEST_WORKERS ?= auto

test: install
	$(BIN)/python -m ruff check .
	$(BIN)/python -m ruff format --check .
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

test-all: install
	$(BIN)/python -m pytest -q -m ""

lint: install
	$(BIN)/python -m ruff check .
	$(BIN)/python -m ruff format --check .

bench: install
	$(BIN)/python benchmarks/bench_payoff.py

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache
