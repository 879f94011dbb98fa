# Set-up and entry points.  Every target installs what it needs first:
# a virtual environment in .venv with the pinned requirements.
#
#   make smoke          the default study (configs/smoke.yaml) -> results/smoke, reports/smoke
#   make test           the test suite (builds the plugin first)
#   make study CONFIG=configs/paper.yaml CORES=8
#   make install        only the environment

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

.PHONY: install smoke study test plugin clean

install: $(STAMP)

$(STAMP): requirements.txt
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python >= 3.11 is needed"'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -r requirements.txt
	touch $@

plugin: $(STAMP)
	$(BIN)/snakemake $(PLUGIN) --cores $(CORES) --configfile $(CONFIG)

smoke: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --configfile configs/smoke.yaml

study: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --configfile $(CONFIG)

test: plugin
	$(BIN)/pytest

clean:
	rm -rf build .snakemake
