# Two commands on a fresh machine: `make demo` and `make test` (see README.md).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
OUT    ?= runs/quickstart

.PHONY: demo test test-slow lint format bench clean data-snapshot

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,render]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/spectral-jax run configs/quickstart.yaml --out $(OUT)
	@echo "Report: $(OUT)/report.md"

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=10

# the slow variants that `make test` deselects (pytest's `slow` marker, pyproject.toml)
test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m slow

# rewrite spectral_jax/datasets/builtin.npz from the installed colour-science (data/README.md)
data-snapshot: $(STAMP)
	$(BIN)/python -c "from spectral_jax.datasets._builtin import write_snapshot; print(write_snapshot())"

lint: $(STAMP)
	$(BIN)/ruff check spectral_jax tests experiments
	$(BIN)/ruff format --check spectral_jax tests experiments

format: $(STAMP)
	$(BIN)/ruff format spectral_jax tests experiments

bench: $(STAMP)
	$(BIN)/spectral-jax bench --out runs/bench $(BENCH_FLAGS)

clean:
	rm -rf $(VENV) runs .pytest_cache
