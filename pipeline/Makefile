# The stages of `splash run` as file targets, for make's parallelism and its own up-to-date
# rules: bed -> SHARDS shards (`splash inject --shard I/N`) -> merged ejecta -> weighted -> fits
# -> figures, and ejecta -> the splash function. `make -C pipeline -j2 ejecta` runs two shards at once; a second `make` does
# nothing. An interrupted shard resumes from its journal (<shard>.journal) on the next `make`.
#
#   make -C pipeline -j2                      # the study on the shipped bed, two shards
#   make -C pipeline -j2 ejecta CONFIG=$PWD/my.toml BED= SHARDS=4 OUT=$PWD/out
#
# Variables (relative paths are taken from this folder):
#   SPLASH   the binary (default ../target/release/splash; `cargo build --release` first)
#   CONFIG   the config file (default ../data/paper.toml)
#   BED      a prepared bed; empty: generate and relax one into $(OUT)/bed.h5
#   SHARDS   number of inject shards (default 2)
#   THREADS  worker threads per shard (default 1: one core per shard, parallelism from -j)
#   OUT      output folder (default out)
#
# Make compares times, not provenance: touching CONFIG reruns everything after it. `splash run`
# reruns only the stages that read what changed. Both give identical files.

SPLASH  ?= ../target/release/splash
CONFIG  ?= ../data/paper.toml
BED     ?= ../data/beds/paper_seed1.h5
SHARDS  ?= 2
THREADS ?= 1
OUT     ?= out

ifeq ($(strip $(BED)),)
BED_FILE := $(OUT)/bed.h5
else
BED_FILE := $(BED)
endif

SHARD_FILES := $(foreach i,$(shell seq 0 $$(($(SHARDS) - 1))),$(OUT)/shards/ejecta-$(i)-of-$(SHARDS).h5)

.PHONY: all bed ejecta weighted fits splash-function figures clean
.DELETE_ON_ERROR:

all: figures splash-function
bed: $(BED_FILE)
ejecta: $(OUT)/ejecta.h5
weighted: $(OUT)/weighted.h5
fits: $(OUT)/fits.h5
splash-function: $(OUT)/splash_function.h5
figures: $(OUT)/figures/.done

$(OUT) $(OUT)/shards:
	mkdir -p $@

$(OUT)/bed_raw.h5: $(CONFIG) | $(OUT)
	$(SPLASH) generate --config $(CONFIG) --out $@

$(OUT)/bed.h5: $(OUT)/bed_raw.h5 $(CONFIG)
	$(SPLASH) relax --bed $< --config $(CONFIG) --out $@

$(OUT)/shards/ejecta-%-of-$(SHARDS).h5: $(BED_FILE) $(CONFIG) | $(OUT)/shards
	$(SPLASH) inject --bed $(BED_FILE) --config $(CONFIG) --shard $*/$(SHARDS) --threads $(THREADS) --out $@

$(OUT)/ejecta.h5: $(SHARD_FILES)
	$(SPLASH) merge --out $@ $^

$(OUT)/weighted.h5: $(OUT)/ejecta.h5 $(CONFIG)
	$(SPLASH) weight --ejecta $< --out $@ --config $(CONFIG)

# fit also writes $(OUT)/table1.md beside the table.
$(OUT)/fits.h5: $(OUT)/weighted.h5
	$(SPLASH) fit --weighted $< --out $@ --table $(OUT)/table1.csv

# splash-function also writes $(OUT)/splash_function.csv and .json beside it.
$(OUT)/splash_function.h5: $(OUT)/ejecta.h5 $(CONFIG)
	$(SPLASH) splash-function --ejecta $< --config $(CONFIG) --out $@

$(OUT)/figures/.done: $(OUT)/fits.h5 $(OUT)/weighted.h5 $(OUT)/ejecta.h5
	$(SPLASH) plot --fits $(OUT)/fits.h5 --weighted $(OUT)/weighted.h5 --ejecta $(OUT)/ejecta.h5 --out-dir $(OUT)/figures
	touch $@

clean:
	rm -rf $(OUT)
