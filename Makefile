# The two Quickstart commands: `make run` (the main job) and `make test` (the
# whole suite). Each creates the virtual environment .venv when it is missing
# or older than pyproject.toml.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# A CPU build of PyTorch (stable-baselines3 needs one); an unpinned torch may
# resolve to a multi-gigabyte CUDA build. Override with `make TORCH=torch`.
TORCH  ?= torch==2.13.0

.PHONY: run test loo bench clean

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

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dtw.py
	$(BIN)/python benchmarks/bench_camera.py
	$(BIN)/python benchmarks/bench_env.py

clean:
	rm -rf $(VENV) build dist *.egg-info
