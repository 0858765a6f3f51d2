# dustball pipeline. `make all` runs the stages that exist, in order, into
# runs/$(SCENE)/. Each artifact depends on the stage binary, its input
# artifacts and a stamp holding the resolved config sections the stage reads:
# the stamp is rewritten only when those sections change, so a change of one
# section re-runs only the stages that read it.

SCENE ?= small
CONFIG ?= pipeline.toml
RUN := runs/$(SCENE)
BIN := target/release
CFG := --config $(CONFIG) --scene $(SCENE)
SETS ?=
STAGES := dustball-aggregate dustball-config dustball-bench

.PHONY: all aggregate test bench build clean FORCE

all: aggregate

build:
	cargo build --release --bins

$(addprefix $(BIN)/,$(STAGES)): FORCE
	@cargo build --release --bins --quiet

# --- config stamps: rewritten only when the sections' resolved text changes ---
$(RUN)/.aggregate.cfg: FORCE $(BIN)/dustball-config
	@mkdir -p $(RUN)
	@$(BIN)/dustball-config $(CFG) $(SETS) --sections material,aggregate --stamp $@

# --- stage 1 ---
aggregate: $(RUN)/aggregate.parquet
$(RUN)/aggregate.parquet: $(RUN)/.aggregate.cfg $(BIN)/dustball-aggregate
	$(BIN)/dustball-aggregate $(CFG) $(SETS) --run-dir $(RUN)

# --- tests and benchmarks ---
test: build
	cargo test --release
	python3 -m pytest -q tests/python

bench: build
	$(BIN)/dustball-bench $(CFG) aggregate

clean:
	rm -rf runs
FORCE:
