# camchar: every target creates the virtual environment when it is missing.
PYTHON ?= $(shell command -v python3.12 2>/dev/null || ls $$HOME/.pyenv/versions/3.12*/bin/python3.12 2>/dev/null | head -1 || echo python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
MRCAL_VERSION := 2.5.2.post1

.PHONY: setup demo test test-fast bench clean bytecode

$(STAMP): pyproject.toml Makefile
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	$(PY) -m pip install -q --no-deps mrcal==$(MRCAL_VERSION)
	@touch $(STAMP)

setup: $(STAMP)

# The sources' bytecode, as a non-editable install would have it: an editable install has none,
# and where PYTHONDONTWRITEBYTECODE is set every command would compile camchar again (about
# 0.05 s a run). Only stale files are compiled again; Python ignores a .pyc older than its source.
bytecode: $(STAMP)
	@$(PY) -m compileall -q src >/dev/null

demo: bytecode
	$(VENV)/bin/camchar demo --out demo-output --force

test: bytecode
	$(PY) -m pytest -n 2 tests

test-fast: bytecode
	$(PY) -m pytest -n 2 -m "not slow" tests

bench: bytecode
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) demo-output
