# tbvgen — the two commands:
#   make demo    install what is missing, build, simulate a procedural-town log, regenerate its corpus
#   make test    install what is missing, build, run every test
# Other targets: build, asan (unit tests under ASan+UBSan), fuzz, fuzz-campaign (10 M runs per fuzz
# target), bench, bench-corpus (the corpus cost on two fixed logs, docs/performance.md), soak
# (make corpus killed -9 at 24 moments, in every stage and the manifest merge, must end
# byte-identical), doc-images (the pictures in docs/images/ of the sample and a simulated log),
# format, tidy, clean, and corpus (see "Corpus regeneration" below and docs/architecture.md).

SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
CTEST_JOBS ?= $(JOBS)
BIN := $(BUILD)/bin

DEMO_OUT ?= demo-out

.PHONY: all deps build test asan fuzz fuzz-campaign bench bench-corpus demo doc-images format tidy clean help
.DEFAULT_GOAL := help

help:
	@sed -n '1,8p' Makefile | sed 's/^# \{0,1\}//'

deps:
	@scripts/install-deps.sh --slurm

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release > /dev/null

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

test: build
	ctest --test-dir $(BUILD) -j$(CTEST_JOBS) --output-on-failure --timeout 1200

asan: deps
	cmake --preset asan > /dev/null
	cmake --build build-asan -j$(JOBS)
	ctest --preset asan -j$(CTEST_JOBS) -L unit

fuzz: deps
	cmake --preset fuzz > /dev/null
	cmake --build build-fuzz -j$(JOBS)
	@for f in build-fuzz/bin/fuzz_*; do \
	  name=$${f##*/fuzz_}; echo "== $$name ($${FUZZ_SECONDS:-60} s)"; mkdir -p build-fuzz/work/$$name; \
	  $$f -max_total_time=$${FUZZ_SECONDS:-60} -print_final_stats=1 build-fuzz/work/$$name tests/fuzz/corpus/$$name || exit 1; \
	done

# FUZZ_RUNS executions per target (default 10 M), the figures docs/reliability.md records.
fuzz-campaign: deps
	cmake --preset fuzz > /dev/null
	cmake --build build-fuzz -j$(JOBS)
	scripts/fuzz-campaign.sh

demo: build
	@BUILD=$(BUILD) scripts/demo.sh $(DEMO_OUT)

# Per stage CPU, wall and peak RSS per frame on two simulated logs, the floors and shard bytes
# (scripts/bench-corpus.sh; BENCH_DIR keeps the simulated logs between runs).
BENCH_DIR ?= $(BUILD)/bench-corpus
bench-corpus: build
	@BUILD=$(BUILD) scripts/bench-corpus.sh $(BENCH_DIR)

# docs/images/map_raster_7fab2350.png, perturb_contact_sheet_7fab2350.png and sim_ring_cameras.png,
# from the shared sample data (TBV_SAMPLE_DATA, default ../shared/data) read in place.
doc-images: build
	@BUILD=$(BUILD) scripts/make-doc-images.sh

bench: build
	@for b in $(BIN)/tbv_bench_*; do echo "== $$b"; $$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true || exit 1; done

format:
	git ls-files '*.cpp' '*.h' | xargs clang-format -i

tidy: $(BUILD)/CMakeCache.txt
	git ls-files 'pipeline/*.cpp' 'stages/*.cpp' | xargs clang-tidy -p $(BUILD) --quiet

clean:
	rm -rf $(BUILD) build-asan build-fuzz

# ---------------------------------------------------------------------------------------------
# Corpus regeneration
#   make corpus   LOGS=<dataset root | list file> OUT=<dir> [CONFIG=configs/default.yaml] -j N
#   make log      LOG=<raw log dir> OUT=<dir> [CONFIG=...]    one log's chain, its shards included
#                                                            (what a Slurm array task runs)
#   make manifest LOGS=... OUT=... [CONFIG=...]               the corpus manifest alone (a merge)
# Per log: ingest -> groundmesh -> ortho, ingest -> rasterize, ingest -> perturb (the BEV),
# ingest -> egoview, then shard (the log's own OUT/shards/<log_id>-NNN.tar and its shard record);
# then tbv-manifest merges the shard records of all logs into OUT/manifest.json. The config's
# viewpoint (bev, egoview, both) decides which stages run. Every (log, stage) step is
# scripts/run-stage.sh, which compares a stamp of hashes (stage binary, config sections, upstream
# stamps, raw log listing) with what made the current output, so a re-run redoes exactly what is
# missing or stale and says "up to date" otherwise. Bad logs are recorded as failed and the others
# go on (make -k semantics without -k).
# ---------------------------------------------------------------------------------------------
CONFIG ?= configs/default.yaml
OUT ?= out
TBV_THREADS ?= 0
export TBV_THREADS
TBV_BIN_DIR ?= $(abspath $(BIN))
export TBV_BIN_DIR
LOG_STAGES := ingest groundmesh ortho rasterize perturb egoview shard
upstream_ingest :=
upstream_groundmesh := ingest
upstream_ortho := ingest groundmesh
upstream_rasterize := ingest
upstream_perturb := ingest
upstream_egoview := ingest
# '?': the shard stage runs even when one of these did not complete (or the viewpoint does not
# need it): it then records the log as failed, with the first error, for the manifest.
upstream_shard := ?ortho ?rasterize ?perturb ?egoview

ifneq ($(LOG),)
LOG_DIRS := $(abspath $(LOG))
else ifneq ($(LOGS),)
LOG_DIRS := $(shell scripts/list-logs.sh $(LOGS))
endif
log_id = $(notdir $(1))
stamp = $(OUT)/$(call log_id,$(1))/.tbv/$(2).stamp
FINAL_STAMPS := $(foreach d,$(LOG_DIRS),$(call stamp,$(d),shard))

.PHONY: corpus log manifest corpus-check print-log-stages FORCE
FORCE:

print-log-stages:
	@echo $(LOG_STAGES)

corpus-check:
	@if [ -z "$(strip $(LOG_DIRS))" ]; then echo "make corpus: no logs found (set LOGS=<dataset root or list file>, or LOG=<dir>)" >&2; exit 2; fi

# One rule per (log, stage): its prerequisites are the upstream stamps.
define LOG_STAGE_RULE
$(call stamp,$(1),$(2)): $(foreach u,$(patsubst ?%,%,$(upstream_$(2))),$(call stamp,$(1),$(u))) FORCE | corpus-binaries
	@scripts/run-stage.sh $(2) $(1) $(OUT) $(CONFIG) $(foreach u,$(upstream_$(2)),'$(u)')
endef
$(foreach d,$(LOG_DIRS),$(foreach s,$(LOG_STAGES),$(eval $(call LOG_STAGE_RULE,$(d),$(s)))))

# The stage binaries are built first, unless SKIP_BUILD=1 (the tests, which run after the build).
.PHONY: corpus-binaries
ifeq ($(SKIP_BUILD),1)
corpus-binaries: corpus-check
else
corpus-binaries: corpus-check build
endif

log: $(FINAL_STAMPS)

# The merge reads the log list on stdin: a command line of 1,000 log folders is too long for sh -c.
MANIFEST_CMD = set -o pipefail; $(if $(LOG),echo "$(LOG_DIRS)",scripts/list-logs.sh "$(LOGS)") | \
  "$(TBV_BIN_DIR)/tbv-manifest" --config "$(CONFIG)" --out "$(OUT)" --log-list -

manifest: corpus-check | corpus-binaries
	@$(MANIFEST_CMD)

corpus: $(FINAL_STAMPS)
	@$(MANIFEST_CMD)

# A longer kill -9 / resume test than `make test` runs (20 kill points).
.PHONY: stress
stress: build
	KILLS=$${KILLS:-20} bash tests/e2e/corpus_test.sh $(BUILD)

# Kill anywhere, the long form of kill_anywhere_test (`make test` runs 3 kills): SIGKILL of the
# whole `make corpus` process group at KILLS (default 24) random moments, three inside each
# per-log stage and three inside the manifest merge, a re-run after each; the corpus must end
# byte-identical to an uninterrupted run, no kill may leave a half-written file published, and
# every step must be hit. Prints the kills per step. SEED=N for other moments.
.PHONY: soak
soak: build
	KILLS=$${KILLS:-24} bash tests/e2e/kill_anywhere_test.sh $(BUILD)
