# dustball pipeline. `make all` runs the stages, in order, into runs/$(SCENE)/.
# Each artifact depends on the stage binary, its input artifacts and a stamp
# holding the resolved config sections the stage reads (the list lives in the
# library: `dustball-config --stage NAME`). A stamp is rewritten only when those
# sections change, so a change of one section re-runs only the stages that
# read it: editing [ablation] or [products] re-runs stage 3 alone.

SCENE ?= small
CONFIG ?= pipeline.toml
RUN := runs/$(SCENE)
BIN := target/release
CFG := --config $(CONFIG) --scene $(SCENE)
SETS ?=
OBSERVED ?= data/observations/$(SCENE)_synthetic.csv
STAGES := dustball-aggregate dustball-entry dustball-ablate dustball-fit dustball-flow dustball-collide dustball-config dustball-bench dustball-validate dustball-tools
HEIGHT_M ?= 120e3
FLOW_ARGS ?=

# a target whose recipe fails leaves no artifact behind for make to trust
.DELETE_ON_ERROR:
# one writer per run directory (the stages lock it, a second one exits 2):
# the stages of a scene run one after the other
.NOTPARALLEL:

.PHONY: all aggregate entry entry-resume ablate fit flow test test-fast bench build clean FORCE

all: ablate

build:
	cargo build --release --bins

$(addprefix $(BIN)/,$(STAGES)): FORCE
	@cargo build --release --bins --quiet

# config stamps: rewritten only when the stage's sections change
$(RUN)/.%.cfg: FORCE $(BIN)/dustball-config
	@mkdir -p $(RUN)
	@$(BIN)/dustball-config $(CFG) $(SETS) --stage $* --stamp $@

# stage 1
aggregate: $(RUN)/aggregate.parquet
$(RUN)/aggregate.parquet: $(RUN)/.aggregate.cfg $(BIN)/dustball-aggregate
	$(BIN)/dustball-aggregate $(CFG) $(SETS) --run-dir $(RUN)

# stage 2: the coupled entry (also entry_history.parquet, snapshots/, plots);
# a long run checkpoints itself: `make entry-resume` continues it
entry: $(RUN)/separated.parquet
$(RUN)/separated.parquet: $(RUN)/.entry.cfg $(RUN)/aggregate.parquet $(BIN)/dustball-entry
	$(BIN)/dustball-entry $(CFG) $(SETS) --run-dir $(RUN)

entry-resume: $(RUN)/aggregate.parquet $(BIN)/dustball-entry
	$(BIN)/dustball-entry $(CFG) $(SETS) --run-dir $(RUN) --resume

# stage 3: tracks and the products (light curve, deceleration, scan, trail, wake)
ablate: $(RUN)/lightcurve.parquet
$(RUN)/lightcurve.parquet: $(RUN)/.ablate.cfg $(RUN)/separated.parquet $(BIN)/dustball-ablate
	$(BIN)/dustball-ablate $(CFG) $(SETS) --run-dir $(RUN)

# fitting L (re-runs only the ablation, in memory)
fit: $(RUN)/fit.parquet
$(RUN)/fit.parquet: $(RUN)/.fit.cfg $(RUN)/separated.parquet $(OBSERVED) $(BIN)/dustball-fit
	$(BIN)/dustball-fit $(CFG) $(SETS) --run-dir $(RUN) --observed $(OBSERVED)

# one stationary flow solution over the aggregate (a side tool; always re-run):
# make flow SCENE=draconid96 HEIGHT_M=100e3 FLOW_ARGS=--view-factors
flow: $(RUN)/aggregate.parquet $(BIN)/dustball-flow
	$(BIN)/dustball-flow $(CFG) $(SETS) --run-dir $(RUN) --height-m $(HEIGHT_M) $(FLOW_ARGS)

# The Python side of the tests (pyarrow/pandas/polars load the artifacts, scipy
# and pymsis are independent references) runs in its own environment in the
# tree, made on first use from tests/python/requirements.txt: nothing is
# installed into the system's Python.
VENV := .venv
PYTHON := $(VENV)/bin/python
$(VENV)/.installed: tests/python/requirements.txt
	python3 -m venv $(VENV)
	$(PYTHON) -m pip install -q --disable-pip-version-check -r tests/python/requirements.txt
	@touch $@

# every test, the slow validations (#[ignore = "slow: ..."]) included; CI runs
# this. `make test-fast` leaves the slow ones out.
test: build $(VENV)/.installed
	cargo test --release -- --include-ignored
	$(PYTHON) -m pytest -q tests/python

test-fast: build $(VENV)/.installed
	cargo test --release
	$(PYTHON) -m pytest -q tests/python

bench: build
	$(BIN)/dustball-bench $(CFG) aggregate
	$(BIN)/dustball-bench $(CFG) ablation-accuracy
	$(MAKE) ablate SCENE=draconid96 SETS='--set entry.mode="instant-breakup"'
	$(BIN)/dustball-bench --config $(CONFIG) --scene draconid96 --run-dir runs/draconid96 ablation
	$(BIN)/dustball-validate $(CFG) sticking
	$(BIN)/dustball-bench $(CFG) collide-timestep
	$(BIN)/dustball-bench --config $(CONFIG) dem
	$(BIN)/dustball-bench --config $(CONFIG) kernels
	$(BIN)/dustball-validate $(CFG) flow-validation
	$(BIN)/dustball-bench --config $(CONFIG) --scene draconid96 flow
	$(BIN)/dustball-bench --config $(CONFIG) --scene draconid96 view-factors --rays 1000,10000
	$(MAKE) aggregate
	$(BIN)/dustball-bench $(CFG) --run-dir $(RUN) coupling --factors 0.5,1,2

clean:
	rm -rf runs
FORCE:
