# Two commands do all the set-up on a fresh machine:
#   make demo   create .venv, install, reproduce the report, benchmark agents vs baselines (nominal and
#               under disturbances); figures and tables in results/
#   make test   create .venv, install, run the test suite
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
# A CPU build of torch keeps installs to seconds; override (e.g. TORCH_SPEC=torch) to take another build.
TORCH_SPEC ?= torch==2.13.0
OUT ?= results

.PHONY: venv demo test lint cards clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip >/dev/null
	$(BIN)/pip install "$(TORCH_SPEC)" || $(BIN)/pip install "torch>=2.2"
	$(BIN)/pip install -e ".[train,dev,ray]"
	touch $@

venv: $(BIN)/.installed

demo: venv
	$(BIN)/python -m baselines.report --out $(OUT)/report
	$(BIN)/python -m rwvtol_gym.benchmark --out $(OUT) --episodes 10
	$(BIN)/python -m rwvtol_gym.robustness --out $(OUT) --episodes 10 --seeds-per-agent 1 \
		--condition nominal --condition mismatch

# Across the machine's cores (pytest-xdist), one test file per worker at a time: a file's tests share its
# fixtures and the Ray tests their cluster.
test: venv
	$(BIN)/python -m pytest -q -n auto --dist loadfile

# After training: the model card README.md of every finished run under agents/, from its files.
cards: venv
	$(BIN)/python -m rwvtol_gym.hub cards

lint: venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
