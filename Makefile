# Anatomical calibration of body-worn IMUs: reproducible study.
# Every target builds the pinned environment first; a fresh clone needs only `make <target>`.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
UV_VERSION := 0.13.14
# the unit tests on 2 workers (pytest-xdist); PYTEST_ARGS= (empty) runs them in one process
PYTEST_ARGS ?= -n 2
# One BLAS thread per process (an environment setting wins): make runs 2 notebook kernels, 2 test workers or 2
# cohort workers at once, and two processes whose OpenBLAS threads spin against each other on 2 cores took 376 s
# each for notebook 02's mixed models instead of 6.5 s (one thread each; 5.8 s for one process alone; the fits
# themselves also limit their BLAS threads, analysis.study.stats.FIT_BLAS_THREADS).
BLAS_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= $(BLAS_THREADS)
export MKL_NUM_THREADS ?= $(BLAS_THREADS)

.DEFAULT_GOAL := help
.PHONY: help env lock lint test paper notebooks data templates bench accuracy lab clean distclean FORCE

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
SHARED_DIR := $(or $(KONG_SHARED_DIR),../shared)
ifeq ($(wildcard $(SHARED_DIR)/datasets/opensense_example),)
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
# a path as the notebooks get it: relative to the repository when inside it, else absolute (make paper's
# sub-make runs in a mirror of the repository elsewhere, so a path with .. would lead somewhere else)
in_repo     = $(patsubst $(CURDIR)/%,%,$(abspath $(1)))
STUDY_DIR  := $(call in_repo,$(STUDY))
BOX_STUDY_DIR := $(call in_repo,$(BOX_STUDY))
NB_OUT     := build/notebooks
# what make paper writes: each folder replaced whole, all of them only when every notebook succeeded
PAPER_FOLDERS := figures build/results $(NB_OUT)
ifneq ($(STUDY_DIR),$(DEFAULT_STUDY)) # another study: all its outputs go to build/studies/<name>/; 10 and 12 read no study
NB_STUDY   := build/studies/$(notdir $(STUDY_DIR))
NB_OUT     := $(NB_STUDY)/notebooks
NB_PARAMS  := study_dir=$(STUDY_DIR) box_study_dir=$(BOX_STUDY_DIR) figures_dir=$(NB_STUDY)/figures \
	results_dir=$(NB_STUDY)/results
NAMES      := $(filter-out 10_% 12_%,$(NAMES))
PAPER_FOLDERS := $(NB_STUDY)/figures $(NB_STUDY)/results $(NB_OUT)
endif

lint: $(STAMP) ## Lint the package, tests and notebooks with ruff (rules in pyproject.toml)
	$(VENV)/bin/ruff check analysis tests notebooks

test: $(STAMP) data lint ## Run the whole test suite (ruff, unit tests, then the notebooks with nbval)
	$(PY) -m pytest $(PYTEST_ARGS)
ifeq ($(NOTEBOOKS),)
	@echo "make test: no notebooks/[0-9][0-9]_*.ipynb yet; skipping nbval."
else
	$(NBVAL)
endif

# a sub-make runs the notebooks, $(JOBS) at a time unless make got -jN, each one's output in one piece; it runs
# under `analysis.notebooks paper` (notebooks/README.md): in a mirror of the repository whose PAPER_FOLDERS are
# staging copies, swapped in only when every notebook succeeded; a stop signal ends every process of the run.
# One simple command per line (no shell), so that make passes SIGTERM straight on to it.
# the notebooks share one cache of the reduced study (analysis/study/cache.py): the repository's, not the mirror's
paper: export KONG_REDUCED_CACHE_DIR ?= $(CURDIR)/build/cache/reduced
paper: $(STAMP) $(if $(filter $(DEFAULT_STUDY),$(STUDY_DIR)),data,$(STUDY_DIR)) build/notebooks.mk ## Run every notebook: figures/, build/notebooks/ (STUDY=data/<s>: build/studies/<s>/); all or nothing
	@$(PY) -m analysis.notebooks paper --root $(CURDIR) $(PAPER_FOLDERS:%=--folder %) -- $(MAKE) --no-print-directory \
		-Otarget $(if $(filter -j%,$(MAKEFLAGS)),,-j$(JOBS)) STUDY=$(STUDY_DIR) BOX_STUDY=$(BOX_STUDY_DIR) \
		$(NAMES:%=$(NB_OUT)/%.ipynb)

notebooks: ## Re-execute the notebooks on the default study and store them in notebooks/ (what nbval compares)
	@test "$(STUDY_DIR)" = "$(DEFAULT_STUDY)" || { echo "make notebooks: the stored outputs are the default study's" >&2; exit 2; }
	@mkdir -p build
	@touch build/notebooks.started
	@$(MAKE) --no-print-directory paper
	@! find $(NOTEBOOKS) -newer build/notebooks.started | grep . || { echo "saved during the run: nothing stored" >&2; exit 1; }
	@for n in $(NAMES); do cmp -s $(NB_OUT)/$$n.ipynb notebooks/$$n.ipynb || { cp $(NB_OUT)/$$n.ipynb \
		notebooks/.$$n.$$$$.tmp && mv notebooks/.$$n.$$$$.tmp notebooks/$$n.ipynb && echo "stored notebooks/$$n.ipynb"; }; done

# in the sub-make: prerequisites from each notebook's "kong": {"depends_on": [...]}, as DEPS_<name> := ...
ifneq ($(filter $(NB_OUT)/%,$(MAKECMDGOALS)),)
include build/notebooks.mk
$(foreach n,$(NAMES),$(eval $(NB_OUT)/$(n).ipynb: $(DEPS_$(n):%=$(NB_OUT)/%.ipynb)))
endif
build/notebooks.mk: $(NOTEBOOKS) analysis/notebooks.py | $(STAMP)
	@mkdir -p $(@D) && $(PY) -m analysis.notebooks deps $(NOTEBOOKS) > $@.$$$$.tmp && mv $@.$$$$.tmp $@

$(NB_OUT)/%.ipynb: notebooks/%.ipynb FORCE | $(STAMP)
	@$(PY) -m analysis.notebooks run $< $@ $(NB_PARAMS)
FORCE:

SIM_INPUTS := $(wildcard analysis/simulate/*.py analysis/simulate/templates/*) analysis/layout.py analysis/frames.py \
	analysis/protocol.py analysis/atomic.py analysis/errors.py analysis/checks.py analysis/paper/published.py

data: $(DEFAULT_STUDY)/recordings.csv ## Generate the default simulated study (and the box experiment) into data/

$(DEFAULT_STUDY)/recordings.csv: $(STAMP) $(SIM_INPUTS)
	$(PY) -m analysis.simulate --out $(DEFAULT_STUDY) --box-out $(DEFAULT_STUDY)-box --progress

templates: $(STAMP) ## Refit the motion templates from ../shared/datasets/kinematics (needs ../shared)
	$(PY) -m analysis.simulate.fitting

# the cohorts are generated (100 subjects: several minutes) into BENCH_COHORT_DIR and reused by later runs while the
# simulator's source is unchanged (BENCH_COHORT_DIR= : unique temporary folders under build/, removed afterwards);
# PEERS=1 also times gaitmap's PcaAlignment in a throwaway venv under build/ (pip, from the registry)
BENCH_COHORTS ?= 5,20,100
BENCH_COHORT_DIR ?= build/bench-cohorts
PEERS ?=
bench: $(STAMP) data ## Time the stages vs the I/O floor, the naive PCA, cohorts (figures/benchmark.*; PEERS=1: gaitmap)
	$(PY) -m analysis.study.bench --cohorts $(BENCH_COHORTS) $(if $(BENCH_COHORT_DIR),--cohort-dir $(BENCH_COHORT_DIR)) \
		$(if $(PEERS),--peers)

# issue 11: four simulated cohorts of ACCURACY_SUBJECTS subjects (full, no device errors, rigid, sagittal), kept in
# build/accuracy-cohorts/ and reused while the simulator is unchanged, analysed two at a time; the rows go to
# results/accuracy/ (committed), which notebook 12 reads (make paper does not regenerate them: about 15 min)
ACCURACY_SUBJECTS ?= 20
accuracy: $(STAMP) ## Accuracy of every estimator against the truth: results/accuracy/ (slow: cohorts of 20 subjects)
	$(PY) -m analysis.study.accuracy --subjects $(ACCURACY_SUBJECTS)

lab: $(STAMP) data ## Open JupyterLab on notebooks/ with the project's kernel, at the explorer (11_explorer)
	$(VENV)/bin/jupyter lab --notebook-dir=$(CURDIR)/notebooks $(CURDIR)/notebooks/11_explorer.ipynb $(LAB_ARGS)

clean: ## Remove build outputs (keeps .venv, data and figures)
	rm -rf build .pytest_cache .hypothesis

distclean: clean ## Also remove .venv and the locking tools
	rm -rf $(VENV) .tools
