# ScatterLab: `make demo` and `make test` each set up everything they need first.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.scatterlab-installed
LLVM_PATH_FILE := $(VENV)/libllvm-path
# three.js for the paint page, from the npm registry (pinned by web/package-lock.json)
VENDOR := src/scatterlab/paint/static/vendor/three.module.js
# First interpreter on PATH that is Python >= 3.11.
PYTHON ?= $(shell for p in python3 python3.13 python3.12 python3.11; do \
	command -v $$p >/dev/null 2>&1 && $$p -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null \
	&& { echo $$p; break; }; done)
RUN = DRJIT_LIBLLVM_PATH="$$(cat $(LLVM_PATH_FILE))" $(VENV)/bin

.PHONY: demo test docs setup dist clean

# The default juice (0.8 g/l, 4 days storage), about two minutes on 2 CPU cores; out/juice.preview.png is
# its denoised preview.
demo: setup
	mkdir -p out
	$(RUN)/scatterlab render juice --concentration 0.8 --storage-days 4 --width 400 --height 300 \
		--spp 4096 --time-limit 110 --out out/juice.png --overwrite --denoise

test: setup
	tools/ensure-chromium.sh
	$(RUN)/python -m pytest

# The API reference from the docstrings, into build/docs (warnings are errors).
docs: setup
	rm -rf docs/api/generated
	$(RUN)/python -m sphinx -q -E -W --keep-going -b html docs/api build/docs
	@echo "wrote build/docs/index.html"

# A wheel and an sdist in dist/ (pure Python: no compiled parts).
dist: setup
	rm -rf dist
	$(PY) -m build --outdir dist .

setup: $(STAMP) $(LLVM_PATH_FILE) $(VENDOR)

$(VENDOR): web/package-lock.json tools/vendor-web.sh
	tools/vendor-web.sh

$(PY):
	@if [ -z "$(PYTHON)" ]; then echo "error: ScatterLab needs Python >= 3.11 (python3.11, 3.12 or 3.13 on PATH)" >&2; exit 1; fi
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[all,test,docs]'
	touch $@

$(LLVM_PATH_FILE): $(STAMP) tools/ensure-llvm.sh
	tools/ensure-llvm.sh $(PY) > $@.tmp && mv $@.tmp $@ || { rm -f $@.tmp; exit 1; }

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache web/node_modules src/scatterlab/paint/static/vendor
