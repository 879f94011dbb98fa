# Set-up and entry points.  Every target installs what it needs first:
# a virtual environment in .venv with the pinned requirements.
#
#   make smoke          the default study (configs/smoke.yaml) -> results/smoke, reports/smoke
#   make test           the test suite (builds the plugin first)
#   make study CONFIG=configs/paper.yaml CORES=8
#   make ladder CORES=2  the validation study's N-convergence ladder -> reports/validation-ladder
#   make install        only the environment (the pinned requirements and this package)
#   make test-fast      the unit and style tests only (no Snakemake, no SLURM)

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
CONFIG ?= configs/smoke.yaml
CORES  ?= 2
PLUGIN := build/styles/triaxstyles.so

# the lammps wheel links the mpich wheel's libmpi, which lives in .venv/lib
export LD_LIBRARY_PATH := $(abspath $(VENV))/lib$(if $(LD_LIBRARY_PATH),:$(LD_LIBRARY_PATH))
export OMP_NUM_THREADS ?= 1

.PHONY: install smoke study ladder test test-fast plugin clean

install: $(STAMP)

$(STAMP): requirements.txt pyproject.toml
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python >= 3.11 is needed"'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -r requirements.txt
	# the package itself, editable (the checkout's code runs): `from demtriax import
	# open_study` anywhere in the venv, and the `demtriax` command (demtriax status)
	$(BIN)/pip install --quiet --no-deps --editable .
	touch $@

# the checkout's plugin (tests, demtriax.styles.plugin_lib), against the lammps wheel, through the
# plugin cache build/styles/<key>/ that the studies use too (no Snakemake: it never locks)
plugin: $(STAMP)
	PYTHONPATH=workflow $(BIN)/python -m demtriax.styles --out $(PLUGIN) --jobs $(CORES)

smoke: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --keep-going --configfile configs/smoke.yaml

study: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --keep-going --configfile $(CONFIG)

# every rung of the ladder (a study each, resumable), then its report (demtriax/bench/ladder.py)
LADDER ?= configs/validation-ladder.yaml
ladder: $(STAMP)
	PYTHONPATH=workflow $(BIN)/python -m demtriax.bench.ladder $(LADDER) --cores $(CORES)

test: plugin system-deps
	$(BIN)/pytest

# the every-day tier: the unit and style tests (the physics laws, the config, the plugin's
# styles in LAMMPS), without the Snakemake workflow and SLURM tests of tests/workflow and
# tests/cluster.  `make test` is the whole suite.
test-fast: plugin
	$(BIN)/pytest tests/unit tests/styles

# System packages the tests need: headless Chromium (tests/workflow/test_report_html.py opens
# report.html in it).  Installed with apt-get (Debian package chromium) when missing, as root
# or through sudo; stops with an error if it cannot.  CHROMIUM=/path/to/chromium to use another.
.PHONY: system-deps
CHROMIUM ?= chromium
export CHROMIUM
system-deps:
	@command -v "$(CHROMIUM)" >/dev/null 2>&1 || { \
	  echo "system-deps: $(CHROMIUM) not found: installing the Debian package chromium"; \
	  command -v apt-get >/dev/null 2>&1 || { echo "system-deps: no apt-get here: install Chromium and run make test CHROMIUM=/path/to/chromium" >&2; exit 1; }; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; elif command -v sudo >/dev/null 2>&1; then SUDO=sudo; \
	  else echo "system-deps: apt-get install chromium needs root or sudo" >&2; exit 1; fi; \
	  $$SUDO apt-get update && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y chromium || { echo "system-deps: apt-get install chromium failed" >&2; exit 1; }; \
	  command -v "$(CHROMIUM)" >/dev/null 2>&1 || { echo "system-deps: $(CHROMIUM) still not found after the install" >&2; exit 1; }; }

# Debian packages of the cluster test (tests/cluster brings up a real single-node SLURM:
# munged, mariadbd, slurmdbd, slurmctld, slurmd).  Installed with apt-get when missing, as
# root or through sudo (apt-get update only if the install fails without it); stops with
# an error if they cannot be installed.
CLUSTER_PKGS := slurm-wlm slurmdbd mariadb-server munge
.PHONY: cluster-deps
test: cluster-deps
cluster-deps:
	@missing=; for p in $(CLUSTER_PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "cluster-deps: installing the Debian packages$$missing (tests/cluster runs a real SLURM)"; \
	  command -v apt-get >/dev/null 2>&1 || { echo "cluster-deps: no apt-get here: install$$missing by hand" >&2; exit 1; }; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; elif command -v sudo >/dev/null 2>&1; then SUDO=sudo; \
	  else echo "cluster-deps: apt-get install$$missing needs root or sudo" >&2; exit 1; fi; \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q$$missing \
	  || { $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q$$missing; } \
	  || { echo "cluster-deps: apt-get install$$missing failed" >&2; exit 1; }; \
	fi

# build/ holds the plugin cache (build/styles/<key>/)
clean:
	rm -rf build .snakemake
