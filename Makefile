# featherbond: `make reproduce` and `make test` set everything up in .venv first.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

.PHONY: setup reproduce test lint bench fuzz clean dist installed docs docs-clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

reproduce: $(STAMP)
	$(BIN)/featherbond reproduce --out results/paper

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples docs/build_docs.py docs/conf.py docs/check_site.py .ci
	$(BIN)/mypy
	$(BIN)/lint-imports

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

# property-based tests with many more examples than `make test` runs (tests/engine/conftest.py)
fuzz: $(STAMP)
	HYPOTHESIS_PROFILE=fuzz $(BIN)/python -m pytest -q tests/engine/test_properties.py \
		--hypothesis-show-statistics

# The wheel and the sdist in dist/, checked (twine, check-wheel-contents, and every file of
# src/featherbond in both); `make installed` then runs the installed-package smoke test.
$(VENV)/.dist: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,dist]'
	touch $@

dist: $(VENV)/.dist
	rm -rf dist build src/*.egg-info  # a stale egg-info would carry old files over
	mkdir -p build
	$(BIN)/python -m build --outdir dist . > build/dist.log 2>&1 || (cat build/dist.log; exit 1)
	$(BIN)/twine check --strict dist/*
	$(BIN)/check-wheel-contents dist/*.whl
	$(BIN)/python .ci/check_dist.py dist

installed: dist
	bash .ci/installed.sh $(PYTHON) dist

# The documentation site in docs/_build/html (open docs/_build/html/index.html); warnings
# are errors. The gallery's examples run while it builds.
$(VENV)/.docs: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,docs]'
	touch $@

docs: $(VENV)/.docs
	rm -rf docs/_build  # a stale page of an earlier build would pass unchecked
	$(BIN)/sphinx-build -E -W --keep-going -n -q -b html docs docs/_build/html
	$(BIN)/python docs/check_site.py docs/_build/html

docs-clean:
	rm -rf docs/_build docs/gallery docs/api

clean:
	rm -rf $(VENV) results build dist *.egg-info src/*.egg-info docs/_build docs/gallery docs/api
