# Two entry points for a fresh machine (only Python, pip and venv needed):
#   make demo   - create .venv, install skyloc, run `skyloc demo` on built-in defaults
#   make test   - create .venv, install skyloc with test extras, run the whole test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test venv clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	$(BIN)/python -m skyloc.planning._warm
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/skyloc demo --out results/demo

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

clean:
	rm -rf $(VENV) results .pytest_cache
