# swarmvec's front door. `make help` lists the targets.
#   make sweep   the thesis's experiment: prey_mass 3, 4.5 x recruitment on, off
#   make test    the whole test suite (slow end-to-end tests included; 10-23 min on 2 cores, fresh clone)

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
# re-install only when the project's metadata changes
STAMP  := $(VENV)/.swarmvec-installed
PYTEST_ARGS ?=
SWEEP_ARGS ?=
# the suite's pytest-xdist workers: one per usable CPU, at most 4 (each test may run the
# engine on 2 threads; 0: all in this process). On 2 cores 2 workers took 835-1420 s where one
# process took 1357-1444 s (2026-12-16); 2 workers 591-1361 s on 2026-12-17, by the host's load
TEST_WORKERS ?= $(shell $(PYTHON) -c 'import os; n = min(4, len(os.sched_getaffinity(0))); print(n if n > 1 else 0)')

.DEFAULT_GOAL := help
.PHONY: help venv warm browser test test-fast test-nojit sweep bench lint format clean-cache check-install

help:
	@echo "make venv         create $(VENV), install swarmvec editable with the dev extras, compile the engine"
	@echo "make warm         compile the engine into Numba's cache (make venv does it)"
	@echo "make test         run the whole test suite (slow tests included; TEST_WORKERS=N processes), then test-nojit"
	@echo "make browser      install Debian's chromium + chromium-driver if missing (the viewer's tests)"
	@echo "make test-fast    run the tests not marked slow"
	@echo "make test-nojit   the kernel and physics tests as plain Python (NUMBA_DISABLE_JIT=1)"
	@echo "make sweep        python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off (SWEEP_ARGS=... to add)"
	@echo "make bench        python -m swarmvec.bench"
	@echo "make lint         ruff check"
	@echo "make format       ruff format (the configuration is in pyproject.toml)"
	@echo "make clean-cache  remove Numba's on-disk caches (*.nbi, *.nbc)"
	@echo "make check-install  pip install . (not editable) into a throwaway venv; compose a config from /"

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -e '.[dev]'
	$(PY) -m swarmvec.warm
	@touch $@

# compile the engine into Numba's cache (make venv does it; after a source change, the
# first run does it anyway)
warm: venv
	$(PY) -m swarmvec.warm

# $(call run_pytest,ARGS[,ENV]). pytest exits 5 when it collected no tests: that is a
# failure here, not a pass
define run_pytest
	@echo "$(2) $(PY) -m pytest $(1) $(PYTEST_ARGS)"
	@$(2) $(PY) -m pytest $(1) $(PYTEST_ARGS); rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make: pytest collected no tests (exit 5): failing" >&2; fi; \
	exit $$rc
endef

# the trial viewer's tests drive Debian's Chromium headless; install it when missing (as root,
# with apt), else say so: those tests then fail with the same message, never skip
browser:
	@bash .ci/browser

test: venv browser
	$(call run_pytest,-q -n $(TEST_WORKERS))
	$(MAKE) --no-print-directory test-nojit

test-fast: venv browser
	$(call run_pytest,-q -n $(TEST_WORKERS) -m "not slow")

# the kernels' Python source, run uncompiled: coverage tools see it, and a kernel that only
# works by accident of Numba's typing shows up
test-nojit: venv
	$(call run_pytest,-q tests/test_kernels.py tests/test_physics.py tests/test_geometry.py,NUMBA_DISABLE_JIT=1)

sweep: venv
	$(PY) -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off $(SWEEP_ARGS)

bench: venv
	$(PY) -m swarmvec.bench

lint: venv
	$(PY) -m ruff check swarmvec tests experiments

format: venv
	$(PY) -m ruff format swarmvec tests experiments

clean-cache:
	find . -path ./$(VENV) -prune -o -type f \( -name '*.nbi' -o -name '*.nbc' \) -print -exec rm -f {} +

# the wheel must carry conf/ as swarmvec/conf: install it (not editable) into a throwaway
# venv and compose a config from outside the repository
check-install:
	@tmp=$$(mktemp -d) && trap 'rm -rf "$$tmp"' EXIT && \
	$(PYTHON) -m venv "$$tmp/venv" && \
	"$$tmp/venv/bin/python" -m pip install -q . && \
	cd / && "$$tmp/venv/bin/python" -c "import swarmvec.config as c; \
	d = c.conf_dir(); assert 'site-packages' in str(d), d; \
	cfg = c.compose_one(['prey_mass=4.5']); assert cfg['prey_mass'] == 4.5; \
	print('check-install: ok, conf at', d)" && \
	"$$tmp/venv/bin/python" -m swarmvec --version | grep -q "^swarmvec .*(not a git checkout; engine source " && \
	echo "check-install: ok, python -m swarmvec --version: an installed package, not a checkout"
