# Anatomical calibration of body-worn IMUs: reproducible study.
# Every target builds the pinned environment first; a fresh clone needs only `make <target>`.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
UV_VERSION := 0.13.14
PYTEST_ARGS ?=

.DEFAULT_GOAL := help
.PHONY: help env lock test paper notebooks data templates bench lab clean distclean

help: ## List the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z_-]+:.*## / {printf "  make %-11s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

$(STAMP): environment.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --require-hashes --no-deps -r environment.lock
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $@

env: $(STAMP) ## Build .venv from environment.lock (hashes checked) and install `analysis` editable

UPGRADE ?=
lock: ## Re-resolve requirements.in into environment.lock (pinned, hashed) with uv; existing pins kept unless UPGRADE=--upgrade
	@test -x .tools/bin/uv || ($(PYTHON) -m venv .tools && .tools/bin/python -m pip install --quiet uv==$(UV_VERSION))
	.tools/bin/uv pip compile --quiet --generate-hashes --python-version 3.11 $(UPGRADE) \
		-o environment.lock requirements.in

# The paper's notebooks (notebooks/README.md); nbval re-runs them and compares with their stored outputs.
NOTEBOOKS  := $(sort $(wildcard notebooks/[0-9][0-9]_*.ipynb))
# the real-data notebook's stored outputs need ../shared/datasets; without it nbval skips it
ifeq ($(wildcard ../shared/datasets/opensense_example),)
NOTEBOOKS  := $(filter-out notebooks/10_real_data_validation.ipynb,$(NOTEBOOKS))
endif
NBVAL_ARGS ?=
NBVAL      := $(PY) -m pytest --nbval --nbval-current-env --nbval-sanitize-with notebooks/nbval_sanitize.cfg \
	-p no:cacheprovider $(NBVAL_ARGS) $(NOTEBOOKS)
JOBS       ?= 2
RUN_NOTEBOOKS := $(PY) -m analysis.notebook_runner --jobs $(JOBS)

test: $(STAMP) data ## Run the whole test suite (unit tests, then the notebooks with nbval)
	$(PY) -m pytest $(PYTEST_ARGS)
ifeq ($(NOTEBOOKS),)
	@echo "make test: no notebooks/[0-9][0-9]_*.ipynb yet; skipping nbval."
else
	$(NBVAL)
endif

paper: $(STAMP) data ## Regenerate every table and figure of the paper into figures/ (executed notebooks in build/notebooks/)
	$(RUN_NOTEBOOKS)

notebooks: $(STAMP) data ## Re-execute the notebooks and store their outputs in notebooks/ (for nbval)
	$(RUN_NOTEBOOKS) --inplace

STUDY      := data/kong2016-sim
SIM_INPUTS := $(wildcard analysis/simulate/*.py analysis/simulate/templates/*) analysis/layout.py analysis/frames.py

data: $(STUDY)/recordings.csv ## Generate the default simulated study (and the box experiment) into data/

$(STUDY)/recordings.csv: $(STAMP) $(SIM_INPUTS)
	$(PY) -m analysis.simulate --out $(STUDY) --box-out $(STUDY)-box --progress

templates: $(STAMP) ## Refit the motion templates from ../shared/datasets/kinematics (needs ../shared)
	$(PY) -m analysis.simulate.fitting

bench: $(STAMP) data ## Time the pipeline's stages against the I/O floor (build/bench.json)
	$(PY) -m analysis.study.bench

lab: $(STAMP) ## Open JupyterLab on notebooks/ with the project's kernel
	$(VENV)/bin/jupyter lab --notebook-dir=notebooks

clean: ## Remove build outputs (keeps .venv, data and figures)
	rm -rf build .pytest_cache .hypothesis

distclean: clean ## Also remove .venv and the locking tools
	rm -rf $(VENV) .tools
