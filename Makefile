# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export GLOG_minloglevel := 2

.PHONY: venv demo test lint bench samples desktop clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

samples: venv
	$(BIN)/iaso samples

demo: samples
	$(BIN)/python scripts/demo.py

lint: venv
	$(BIN)/ruff check .

test: lint samples
	$(BIN)/python -m pytest

bench: samples
	$(BIN)/python benchmarks/run_all.py

desktop: venv
	$(BIN)/python -m app.desktop_entry --install

clean:
	rm -rf $(VENV) build *.egg-info
