# Two entry points for a fresh machine (only Python, pip and venv needed):
#   make demo   - create .venv, install skyloc, run `skyloc demo` on built-in defaults
#   make test   - create .venv, install skyloc with test extras, run the whole test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test venv clean docs linkcheck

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

# The API reference and the pages (docs/_build/html/index.html), offline; warnings are errors.
DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -e '.[test,docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP) linkcheck
	$(BIN)/sphinx-build -q -W --keep-going -b html docs docs/_build/html

# Every relative link and image of the Markdown pages resolves to a committed file (no network).
linkcheck:
	$(PYTHON) tools/check_links.py

clean:
	rm -rf $(VENV) results .pytest_cache docs/_build docs/_autosummary docs/api.rst
