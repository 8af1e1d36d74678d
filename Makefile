# Anatomical calibration of body-worn IMUs: reproducible study.
# Every target builds the pinned environment first; a fresh clone needs only `make <target>`.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
UV_VERSION := 0.13.14
PYTEST_ARGS ?=

.DEFAULT_GOAL := help
.PHONY: help env lock test paper notebooks data templates bench lab clean distclean FORCE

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

# The paper's notebooks (notebooks/README.md): `analysis.notebooks run` checks the parameters, runs papermill
# into a temporary file, strips it with nbstripout and renames it; make orders them by their metadata.
NOTEBOOKS  := $(sort $(wildcard notebooks/[0-9][0-9]_*.ipynb))
# the real-data notebook's stored outputs need ../shared/datasets; without it nbval and make paper skip it
ifeq ($(wildcard ../shared/datasets/opensense_example),)
NOTEBOOKS  := $(filter-out notebooks/10_real_data_validation.ipynb,$(NOTEBOOKS))
endif
NBVAL_ARGS ?=
NBVAL      := $(PY) -m pytest --nbval --nbval-current-env --nbval-sanitize-with notebooks/nbval_sanitize.cfg \
	-p no:cacheprovider $(NBVAL_ARGS) $(NOTEBOOKS)
JOBS       ?= 2
NAMES      := $(notdir $(NOTEBOOKS:.ipynb=))
DEFAULT_STUDY := data/kong2016-sim
STUDY      := $(DEFAULT_STUDY)
BOX_STUDY  := $(STUDY)-box
ifeq ($(STUDY),$(DEFAULT_STUDY))
NB_OUT     := build/notebooks
NB_PARAMS  :=
PAPER      := $(NAMES)
else # another study: all its outputs under build/studies/<name>/; notebook 10 reads no study
NB_STUDY   := build/studies/$(notdir $(STUDY:/=))
NB_OUT     := $(NB_STUDY)/notebooks
NB_PARAMS  := -p study_dir $(STUDY) -p box_study_dir $(BOX_STUDY) -p figures_dir $(NB_STUDY)/figures \
	-p results_dir $(NB_STUDY)/results
PAPER      := $(filter-out 10_%,$(NAMES))
endif
# run the sub-make's notebooks $(JOBS) at a time unless `make -jN` was given; output grouped per notebook
SUBMAKE     = $(MAKE) --no-print-directory --output-sync=target $(if $(filter -j%,$(MAKEFLAGS)),,-j$(JOBS))

test: $(STAMP) data ## Run the whole test suite (unit tests, then the notebooks with nbval)
	$(PY) -m pytest $(PYTEST_ARGS)
ifeq ($(NOTEBOOKS),)
	@echo "make test: no notebooks/[0-9][0-9]_*.ipynb yet; skipping nbval."
else
	$(NBVAL)
endif

paper: $(STAMP) $(if $(filter $(DEFAULT_STUDY),$(STUDY)),data) ## Run every notebook: figures/ and build/notebooks/ (STUDY=data/<s>: all into build/studies/<s>/)
	@$(SUBMAKE) $(PAPER:%=$(NB_OUT)/%.ipynb)

notebooks: $(STAMP) data ## Re-execute the notebooks in place on the default study (their outputs are what nbval compares)
	@test "$(STUDY)" = "$(DEFAULT_STUDY)" || { echo "make notebooks stores the default study's outputs: no STUDY=" >&2; exit 2; }
	@$(SUBMAKE) $(NAMES:%=inplace/%)

# DEPS_<name> from each notebook's "kong": {"depends_on": [...]}, for the two rules below (in sub-makes only)
ifneq ($(filter $(NB_OUT)/% inplace/%,$(MAKECMDGOALS)),)
include build/notebooks.mk
endif
build/notebooks.mk: $(NOTEBOOKS) analysis/notebooks.py | $(STAMP)
	@mkdir -p $(@D) && $(PY) -m analysis.notebooks deps $(NOTEBOOKS) > $@.tmp && mv $@.tmp $@

.SECONDEXPANSION:
$(NB_OUT)/%.ipynb: notebooks/%.ipynb $$(addprefix $(NB_OUT)/,$$(addsuffix .ipynb,$$(DEPS_$$*))) FORCE | $(STAMP)
	@$(PY) -m analysis.notebooks run $< $@ $(NB_PARAMS)

inplace/%: notebooks/%.ipynb $$(addprefix inplace/,$$(DEPS_$$*)) | $(STAMP)
	@$(PY) -m analysis.notebooks run $< $<

# atomic writes: nothing to delete on Ctrl-C, and a dependency built on the way is no intermediate file
.PRECIOUS: $(NB_OUT)/%.ipynb
FORCE:

SIM_INPUTS := $(wildcard analysis/simulate/*.py analysis/simulate/templates/*) analysis/layout.py analysis/frames.py

data: $(DEFAULT_STUDY)/recordings.csv ## Generate the default simulated study (and the box experiment) into data/

$(DEFAULT_STUDY)/recordings.csv: $(STAMP) $(SIM_INPUTS)
	$(PY) -m analysis.simulate --out $(DEFAULT_STUDY) --box-out $(DEFAULT_STUDY)-box --progress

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
