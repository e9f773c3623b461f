# Two entry points (README): `make reproduce` and `make test`, the whole set-up on a fresh clone.
# Each creates .venv when missing and installs the project into it with every extra the suite
# needs (test, browser, mcap, cluster), so that `make test` here is what CI runs (.ci/run calls
# exactly `make test`). The install is editable in setuptools' compat mode (a plain path entry):
# its start-up is about 30 ms shorter than the default finder's, the window before the signal
# contract holds (docs/cli.md section 1); where compat mode is gone, the default is used.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
EXTRAS ?= test,browser,mcap,cluster
STAMP  = $(VENV)/.installed-$(EXTRAS)

.PHONY: venv system-deps test reproduce reproduce-quick bench clean mutants

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]" --config-settings editable_mode=compat \
	  || $(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	@touch $(STAMP)

venv: $(STAMP)

# Debian's chromium and tesseract-ocr, for the browser test of `sea view --web`
# (tests/scenarios/test_browser_view.py): installed when missing and apt-get is usable as
# root; otherwise one line says which are missing and why, and that test is skipped.
system-deps:
	@need=""; \
	[ -x /usr/bin/chromium ] || need="$$need chromium"; \
	command -v tesseract >/dev/null 2>&1 || need="$$need tesseract-ocr"; \
	if [ -n "$$need" ]; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    apt-get install -y -qq $$need >/dev/null || { apt-get update -qq && apt-get install -y -qq $$need >/dev/null; }; \
	  else \
	    echo "make: cannot install$$need (needs apt-get as root): the browser test will be skipped"; \
	  fi; \
	fi

test: system-deps $(STAMP)
	MUJOCO_GL=egl $(BIN)/python -m pytest -n auto --dist loadfile --no-loadscope-reorder --durations=15

reproduce: $(STAMP)
	MUJOCO_GL=egl $(BIN)/sea reproduce --out results --overwrite

reproduce-quick: $(STAMP)
	MUJOCO_GL=egl $(BIN)/sea reproduce --quick --out results --overwrite

bench: $(STAMP)
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

# Mutation testing (docs/testing.md; slow, not in CI): cosmic-ray over the critical modules, each
# mutant against its own module's tests, in a copy under results/mutants/work; survivors by
# file:line in results/mutants/report.md.  `make mutants MUTANTS=controllers/guard.py` for one.
MUTANTS ?=
MUTANTS_MINUTES ?= 60

mutants: $(STAMP)
	@$(BIN)/python -c "import cosmic_ray" 2>/dev/null || $(BIN)/python -m pip install --quiet -e ".[mutation]"
	nice -n 10 $(BIN)/python tools/mutants.py $(MUTANTS) --minutes $(MUTANTS_MINUTES)

clean:
	rm -rf $(VENV) results build *.egg-info
