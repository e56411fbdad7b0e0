# nh-envs: `make test` on a fresh machine builds .venv and runs the default test suite.
PY      ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.installed-docs
DOCS_OUT   := docs/_build/html
# -E: read every page again (a warning of an earlier build is never hidden by the cache);
# -W --keep-going: any warning fails the build, after reporting all of them
SPHINXOPTS ?= -E -W --keep-going -q

.PHONY: test bench lint lint-imports venv clean test-slow docs docs-serve

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(VPY) || $(PY) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip
	# torch first, pinned: the CPU wheel that lies on disk (a range would pull a CUDA build)
	$(VPY) -m pip install --quiet torch==2.13.0
	$(VPY) -m pip install --quiet -e ".[all,dev]"
	touch $(STAMP)

test: $(STAMP)
	SDL_VIDEODRIVER=dummy $(VPY) -m pytest -q -n 2 tests

test-slow: $(STAMP)
	SDL_VIDEODRIVER=dummy $(VPY) -m pytest -q -m slow tests

# the headline: the test split, every training seed of every agent (docs/benchmarks.md, "The
# protocol"); `nh-envs bench --suite dev` is for development and every choice
bench: $(STAMP)
	$(VENV)/bin/nh-envs bench --suite test --policies all --out results/ --overwrite

# ruff (lint + format check), mypy and the import contracts of pyproject.toml; any failure stops
lint: $(STAMP)
	$(VPY) -m ruff check nh_envs baselines agents tests benchmarks
	$(VPY) -m ruff format --check nh_envs baselines agents tests benchmarks
	$(VPY) -m mypy
	$(MAKE) lint-imports

# the layers nh_envs core <- baselines <- agents <- nh_envs.bench ([tool.importlinter])
lint-imports: $(STAMP)
	$(VENV)/bin/lint-imports --no-cache --no-logo

# the documentation site (docs/README.md): the `docs` extra on top of make test's install
$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(VPY) -m pip install --quiet -e ".[all,dev,docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	SDL_VIDEODRIVER=dummy MPLBACKEND=Agg $(VPY) -m sphinx $(SPHINXOPTS) -b html docs $(DOCS_OUT)
	@echo "docs: $(DOCS_OUT)/index.html (serve: make docs-serve)"

docs-serve: docs
	$(VPY) -m http.server --bind 127.0.0.1 --directory $(DOCS_OUT) 8000

clean:
	rm -rf $(VENV) build *.egg-info docs/_build docs/envs docs/api docs/_generated
