# marine_pz: `make train` runs the main job, `make test` runs every test. Both set everything up first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install train test lint bench clean

$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "torch==2.13.0"
	$(PY) -m pip install --quiet -e ".[render,train,bench,dev,sb3,rllib,torchrl]"
	touch $(STAMP)

install: $(STAMP)

train: install
	$(PY) training/single_agent.py

test: install
	$(PY) -m ruff check marine_pz tests training examples
	$(PY) -m pytest -q

lint: install
	$(PY) -m ruff check marine_pz tests training examples
	$(PY) -m ruff format --check marine_pz tests training examples

bench: install
	OMP_NUM_THREADS=1 $(PY) -m marine_pz.bench

clean:
	rm -rf $(VENV) build *.egg-info
