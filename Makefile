# floornav's front door. Every target installs missing Debian packages first (scripts/install-deps).
BUILD ?= build
SAN_BUILD ?= build-sanitize
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
JOBS ?= $(shell nproc)
OUT ?= out/demo
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo test bench sanitize fuzz fuzz-build fuzz-smoke soak format \
  format-check clean train train-cv

all: build

deps:
	@bash scripts/install-deps

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_FLAGS)

configure: $(BUILD)/build.ninja

build: deps configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	bash scripts/demo $(BUILD) $(OUT)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/bin/floornav bench

sanitize: deps
	cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFLOORNAV_SANITIZE=ON \
	  -DFLOORNAV_BUILD_BENCHMARKS=OFF $(CMAKE_FLAGS)
	cmake --build $(SAN_BUILD) -j $(JOBS)
	FLOORNAV_SANITIZED=1 ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir $(SAN_BUILD) --output-on-failure -j $(JOBS)

# Every libFuzzer target (fuzz/) for FUZZ_SECONDS each, one at a time, in a clang build with
# ASan + UBSan. New corpus entries go to $(FUZZ_BUILD)/corpus/<target>; a crash stops the run
# and its input is left as $(FUZZ_BUILD)/crash-* (copy it to fuzz/crashes/<target>/ with the
# fix, so make test replays it). docs/limits.md.
FUZZ_TARGETS = map_yaml map_image camera_file intrinsics world_yaml views_csv moving_ai_map \
  moving_ai_scen votes config p2os_stream web_request recording mcap foxglove_ws
fuzz-build: deps
	cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_COMPILER=clang++-14 -DFLOORNAV_FUZZ=ON -DFLOORNAV_BUILD_BENCHMARKS=OFF \
	  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
	  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" $(CMAKE_FLAGS)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_targets

# CI's short check: the clang build of every target, and each replaying its corpus and past
# crashes once under ASan + UBSan (no random inputs: the same result every run).
fuzz-smoke: fuzz-build
	@for t in $(FUZZ_TARGETS); do \
	  echo "fuzz-smoke: $$t"; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  $(FUZZ_BUILD)/bin/fuzz_$$t -runs=0 -rss_limit_mb=3000 -timeout=10 \
	    fuzz/corpus/$$t $$(test -d fuzz/crashes/$$t && echo fuzz/crashes/$$t) || exit 1; \
	done

fuzz: fuzz-build
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t fuzz/crashes/$$t; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  $(FUZZ_BUILD)/bin/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) \
	    -rss_limit_mb=3000 -timeout=10 -max_len=65536 -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_BUILD)/crash-$$t- \
	    $(FUZZ_BUILD)/corpus/$$t fuzz/corpus/$$t fuzz/crashes/$$t || exit 1; \
	done

format:
	git ls-files '*.cc' '*.h' | xargs clang-format -i

format-check:
	git ls-files '*.cc' '*.h' | xargs clang-format --dry-run --Werror

clean:
	rm -rf $(BUILD) $(SAN_BUILD) $(FUZZ_BUILD)

# The full acceptance run (docs/mission.md): 20 random goals on the office and three real maps.
.PHONY: acceptance
acceptance: build
	$(BUILD)/bin/floornav acceptance --out out/acceptance

# The long soak (docs/limits.md): SOAK_MISSIONS short missions in one process in the release
# build, then SOAK_SAN_MISSIONS of them under the sanitizers (the sanitizer build of `make
# sanitize`); fails on a crash, a sanitizer report, a mission error or memory growth (judged in
# the release run: the sanitizer's quarantine holds freed memory on purpose).
SOAK_MISSIONS ?= 1000
SOAK_SAN_MISSIONS ?= 100
soak: build
	$(BUILD)/bin/floornav soak --missions $(SOAK_MISSIONS) --out out/soak
	cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFLOORNAV_SANITIZE=ON \
	  -DFLOORNAV_BUILD_BENCHMARKS=OFF $(CMAKE_FLAGS)
	cmake --build $(SAN_BUILD) -j $(JOBS) --target floornav
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(SAN_BUILD)/bin/floornav soak --missions $(SOAK_SAN_MISSIONS) --max-memory-growth 1 \
	  --out out/soak-sanitized

# The full evaluation suite (docs/eval.md): every study on tune and validation, written to
# out/eval/, and docs/results.md regenerated from it (naming the commit and the data).
.PHONY: eval
# EVAL_STUDIES="a b": re-run only these studies and merge them into out/eval's earlier table
# (docs/results.json, the committed table's measurements, when out/eval has none).
EVAL_STUDIES ?=
eval: build
	$(if $(EVAL_STUDIES),@mkdir -p out/eval && { test -f out/eval/results.json || \
	  cp docs/results.json out/eval/results.json; })
	$(BUILD)/bin/floornav eval --suite full --out out/eval --splits eval/splits.yaml \
	  $(if $(EVAL_STUDIES),--merge $(foreach s,$(EVAL_STUDIES),--study $(s))) \
	  --commit "$$(git rev-parse --short HEAD)$$(git diff --quiet HEAD || echo -dirty)"
	cp out/eval/results.md docs/results.md
	cp out/eval/results.json docs/results.json

# Trains the learned floor segmenter (docs/vision.md) on the CPU and writes the shipped model
# and its training record into src/floornav/vision/models/. Never part of `make test`.
train: configure
	@bash scripts/install-deps --train
	bash train/floor_segmenter/run.sh $(BUILD)

# The block cross-validation inside the tune photos that chose the training data and the
# threshold (docs/vision.md); about 45 minutes on two cores. Writes only under $(BUILD).
train-cv: configure
	@bash scripts/install-deps --train
	bash train/floor_segmenter/cross_validate.sh $(BUILD)
