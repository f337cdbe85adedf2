# The two Quickstart commands: `make run` (the main job) and `make test` (the
# test suite, on 2 workers, but for the tests marked slow). Each creates the
# virtual environment .venv when it is missing or older than pyproject.toml.
# `make test-slow` runs the slow ones (end-to-end runs, the docs' code, an
# installed wheel, the tslearn cross-checks), `make check` is the fast lane
# (the numerical kernels and data formats, no simulation), `make docs` the
# documentation site (strict: a warning fails), `make mutation` mutation
# testing of core/ and the judge (tens of minutes; docs/development.md). CI
# runs test, test-slow, docs.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# A CPU build of PyTorch (stable-baselines3 needs one); an unpinned torch may
# resolve to a multi-gigabyte CUDA build. Override with `make TORCH=torch`.
TORCH  ?= torch==2.13.0

.PHONY: run test test-slow check docs mutation loo bench clean

# pytest-xdist workers: one per core of this 2-core machine
WORKERS ?= 2
# the fast lane: numerics and formats, a few short episodes at most
CHECK_TESTS := tests/test_dtw.py tests/test_generalization.py tests/test_trajectory.py \
	tests/test_paths.py tests/test_properties.py tests/test_judge.py tests/test_features.py \
	tests/test_snapshot.py tests/test_numerics_without_mujoco.py tests/test_io.py

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet "$(TORCH)"
	$(BIN)/python -m pip install --quiet -e ".[test,bench,ray]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/cgda execute --action wax --agent ga --seed 0 --max-evals 2000 --until human-level

loo: $(STAMP)
	$(BIN)/cgda loo

test: $(STAMP)
	$(BIN)/python -m pytest -n $(WORKERS) -m "not slow"

test-slow: $(STAMP)
	$(BIN)/python -m pytest -n $(WORKERS) -m slow

check: $(STAMP)
	$(BIN)/python -m pytest -q -n $(WORKERS) -m "not slow" $(CHECK_TESTS)

DOCS_STAMP := $(VENV)/.installed-docs

$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs docs/_build/html

MUTATION_STAMP := $(VENV)/.installed-mutation
# the real recordings some of the tests read (tests/conftest.py); mutmut runs them from mutants/
XGNITIVE ?= $(abspath ../shared/datasets/xgnitive-icra2018)

$(MUTATION_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[mutation]"
	touch $(MUTATION_STAMP)

# mutmut's settings are pyproject.toml's [tool.mutmut]; its state (and the mutated copy) is mutants/
mutation: $(MUTATION_STAMP)
	CGDA_XGNITIVE=$(XGNITIVE) MUJOCO_GL=egl $(BIN)/mutmut run --max-children $(WORKERS)
	$(BIN)/mutmut export-cicd-stats
	cat mutants/mutmut-cicd-stats.json

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dtw.py
	$(BIN)/python benchmarks/bench_camera.py
	$(BIN)/python benchmarks/bench_env.py

clean:
	rm -rf $(VENV) build dist *.egg-info docs/_build docs/generated mutants
