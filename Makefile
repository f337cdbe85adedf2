# The two Quickstart commands: `make run` (the main job) and `make test` (the
# whole suite). Each creates the virtual environment .venv when it is missing
# or older than pyproject.toml. `make check` is the fast lane (the tests not
# marked slow), `make docs` the documentation site (strict: a warning fails).

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# A CPU build of PyTorch (stable-baselines3 needs one); an unpinned torch may
# resolve to a multi-gigabyte CUDA build. Override with `make TORCH=torch`.
TORCH  ?= torch==2.13.0

.PHONY: run test check docs loo bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet "$(TORCH)"
	$(BIN)/python -m pip install --quiet -e ".[test,bench,ray]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/cgda execute --action wax --agent ga --seed 0 --max-evals 2000

loo: $(STAMP)
	$(BIN)/cgda loo

test: $(STAMP)
	$(BIN)/python -m pytest

check: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

DOCS_STAMP := $(VENV)/.installed-docs

$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs docs/_build/html

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dtw.py
	$(BIN)/python benchmarks/bench_camera.py
	$(BIN)/python benchmarks/bench_env.py

clean:
	rm -rf $(VENV) build dist *.egg-info docs/_build docs/generated
