# Two commands on a fresh machine: `make demo` and `make test` (see README.md).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
OUT    ?= runs/quickstart

.PHONY: demo demo-plan test test-slow lint format bench clean data-snapshot

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,render]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/spectral-jax run configs/quickstart.yaml --out $(OUT)
	@echo "Report: $(OUT)/report.md"

# plan the example scenes' representations (data/scenes/, README "spectral-jax plan")
PLAN_OUT ?= runs/plan
demo-plan: $(STAMP)
	$(BIN)/spectral-jax plan data/scenes/colorchecker_fl11_led.xml --budget 1.0 --holdout \
		--out $(PLAN_OUT)/colorchecker --write-scene $(PLAN_OUT)/colorchecker/planned.xml --constrained
	$(BIN)/spectral-jax plan data/scenes/rgb_and_bitmap.xml --budget 1.0 --out $(PLAN_OUT)/rgb_and_bitmap
	@echo "Reports: $(PLAN_OUT)/colorchecker/report.md $(PLAN_OUT)/rgb_and_bitmap/report.md"

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder --durations=10

# the slow variants that `make test` deselects (pytest's `slow` marker, pyproject.toml)
test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder -m slow

# rewrite spectral_jax/datasets/builtin.npz from the installed colour-science (data/README.md)
data-snapshot: $(STAMP)
	$(BIN)/python -c "from spectral_jax.datasets._builtin import write_snapshot; print(write_snapshot())"

lint: $(STAMP)
	$(BIN)/ruff check spectral_jax benchmarks tests experiments
	$(BIN)/ruff format --check spectral_jax benchmarks tests experiments

format: $(STAMP)
	$(BIN)/ruff format spectral_jax benchmarks tests experiments

# speed and accuracy (benchmarks/, outside the package; README section 7); e.g.
# BENCH_FLAGS=--quick, or BENCH_FLAGS='--only frontier'
bench: $(STAMP)
	$(BIN)/python -m benchmarks --out runs/bench $(BENCH_FLAGS)

clean:
	rm -rf $(VENV) runs .pytest_cache
