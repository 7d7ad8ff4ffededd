# The README's commands. Everything installs into .venv (and tests/validators/node_modules);
# nothing needs to be set up by hand on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip --disable-pip-version-check -q
STAMP  := $(VENV)/.installed-$(shell cksum < pyproject.toml | cut -d' ' -f1)
NODE_DIR := tests/validators

.PHONY: run test lint bench install browser validators clean fuzz

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(VENV)/bin/python pyproject.toml
	$(PIP) install -e ".[test]"
	$(PY) -m manikin._warmup
	rm -f $(VENV)/.installed-*
	touch $@

install: $(STAMP)

# Debian's Chromium for the browser tests (never `playwright install`: it downloads a browser).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian's chromium for the browser tests"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
	    -o DPkg::Lock::Timeout=300 chromium chromium-driver >/dev/null; }

# The Khronos glTF validator and the X_ITE X3D browser, exact versions from the lock file.
validators: $(NODE_DIR)/node_modules/.package-lock.json

$(NODE_DIR)/node_modules/.package-lock.json: $(NODE_DIR)/package-lock.json
	@if [ -f $(NODE_DIR)/package-lock.json ]; then \
	  npm ci --prefix $(NODE_DIR) --no-audit --no-fund --loglevel=error; fi

# The studio on http://127.0.0.1:8080/ with the adult, child and dog; work is saved in
# ./studio-project (autosave). Stop with Ctrl-C.
run: $(STAMP)
	$(VENV)/bin/manikin info humanoid
	$(VENV)/bin/manikin studio --project studio-project

lint: $(STAMP)
	$(PY) -m ruff check src tests benchmarks examples

test: lint browser validators
	$(PY) -m pytest -q

# The long fuzz run of every reader (FUZZ_COUNT inputs each; failing inputs saved in
# fuzz-failures/); the normal suite runs a few thousand per reader (tests/fuzz/test_fuzz.py).
FUZZ_COUNT ?= 100000
fuzz: $(STAMP)
	$(PY) -m tests.fuzz --count $(FUZZ_COUNT) --out fuzz-failures

bench: $(STAMP)
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) .pytest_cache $(NODE_DIR)/node_modules
