# Two entry points (README): `make reproduce` and `make test`.
# Each creates .venv when missing and installs the project into it (with the test and
# cluster extras, so that the Ray tests of sea sweep run rather than skip).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  = $(VENV)/.installed-$(EXTRAS)
EXTRAS ?= test,cluster

.PHONY: venv test reproduce reproduce-quick bench clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	@touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	MUJOCO_GL=egl $(BIN)/python -m pytest

reproduce: $(STAMP)
	MUJOCO_GL=egl $(BIN)/sea reproduce --out results --overwrite

reproduce-quick: $(STAMP)
	MUJOCO_GL=egl $(BIN)/sea reproduce --quick --out results --overwrite

bench: $(STAMP)
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) results build *.egg-info
