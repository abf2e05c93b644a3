# Two commands on a fresh machine with only Python 3: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
PYTEST_ARGS ?=
# Workers for the tests that run on simulated time (pytest-xdist's -n: a number, or auto for
# one per core).
TEST_JOBS ?= auto

# The host's lock: the exact version and hashes of every dependency with all extras, resolved for
# CPython 3.11 on x86_64 Linux (this machine and CI). pyproject.toml keeps lower bounds only (they
# say what B1 gets from Debian); `make lock` re-resolves the newest versions within them. Another
# interpreter cannot use the lock and installs from those bounds instead, with a note.
LOCK       := requirements/host.lock
LOCK_TOOLS := $(VENV)/lock-tools
LOCK_FITS  := import platform, sys; sys.exit(not (sys.version_info[:2] == (3, 11) and \
              sys.platform == "linux" and platform.machine() == "x86_64"))
LOCK_HEADER := \
	"\# The host's lock: auh-ccpp's dependencies with all extras at exact versions, with hashes," \
	"\# for CPython 3.11 on x86_64 Linux. The boards do not install from it. \`make lock\` refreshes" \
	"\# it and \`make install\` installs from it, then auh-ccpp itself (left unpinned at the end)" \
	"\# with pip install --no-deps -e ."

.PHONY: install lock demo test test-fast lint clean

$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	if $(BIN)/python -c '$(LOCK_FITS)'; then \
	    $(BIN)/python -m pip install --quiet --require-hashes -r $(LOCK) && \
	    $(BIN)/python -m pip install --quiet --no-deps -e .; \
	else \
	    echo "note: $(LOCK) is for CPython 3.11 on x86_64 Linux; installing from pyproject.toml"; \
	    $(BIN)/python -m pip install --quiet -e '.[all]'; \
	fi
	touch $(STAMP)

install: $(STAMP)

# The project itself is installed apart (pip install --no-deps -e .), so pip-compile leaves it out
# (--unsafe-package): naming it would write this checkout's path into the lock.
lock:
	@$(PYTHON) -c '$(LOCK_FITS)' || \
	    { echo "make lock: $(LOCK) is for CPython 3.11 on x86_64 Linux; PYTHON=$(PYTHON) is not"; exit 1; }
	$(PYTHON) -m venv $(LOCK_TOOLS)
	$(LOCK_TOOLS)/bin/python -m pip install --quiet 'pip-tools>=7.4'
	CUSTOM_COMPILE_COMMAND="make lock" $(LOCK_TOOLS)/bin/pip-compile --quiet --upgrade \
	    --generate-hashes --extra all --strip-extras --no-emit-index-url --no-emit-find-links \
	    --unsafe-package auh-ccpp --output-file $(LOCK) pyproject.toml
	{ printf '%s\n' $(LOCK_HEADER); cat $(LOCK); } > $(LOCK).new && mv $(LOCK).new $(LOCK)

demo: install
	$(BIN)/auh-sil run paper-case2 --out runs/demo

lint: install
	$(BIN)/ruff check .
	$(BIN)/mypy

# The suite in two passes. Most tests run on simulated time (lockstep SIL, or no clock at all),
# so their outcome does not depend on the host's load: they share the cores (tests/conftest.py
# keeps tests that share a fixture on one worker). The wall-clock tests (deadlines, stall limits,
# real-time plants) then run one after another, with only the emulated ARMv7 flight beside them
# on another core. A pass that PYTEST_ARGS leaves empty exits 5, which is not a failure.
XDIST := -n $(TEST_JOBS) --dist loadgroup
PASS_OK := rc=$$?; [ $$rc -eq 0 ] || [ $$rc -eq 5 ] || exit $$rc

test: lint
	$(BIN)/python -m pytest $(XDIST) -m "not wallclock" $(PYTEST_ARGS); $(PASS_OK)
	$(BIN)/python -m pytest $(XDIST) -m wallclock $(PYTEST_ARGS); $(PASS_OK)

test-fast: lint
	$(BIN)/python -m pytest $(XDIST) -m "not slow and not arm and not fuzz" $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) build dist *.egg-info runs .pytest_cache .ruff_cache
