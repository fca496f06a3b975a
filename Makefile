# floornav's front door. Every target installs missing Debian packages first (scripts/install-deps).
BUILD ?= build
SAN_BUILD ?= build-sanitize
JOBS ?= $(shell nproc)
OUT ?= out/demo
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo test bench sanitize format format-check clean train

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

format:
	git ls-files '*.cc' '*.h' | xargs clang-format -i

format-check:
	git ls-files '*.cc' '*.h' | xargs clang-format --dry-run --Werror

clean:
	rm -rf $(BUILD) $(SAN_BUILD)

# The full acceptance run (docs/mission.md): 20 random goals on the office and three real maps.
.PHONY: acceptance
acceptance: build
	$(BUILD)/bin/floornav acceptance --out out/acceptance

# Trains the learned floor segmenter (docs/vision.md) on the CPU and writes the shipped model
# and its training record into src/floornav/vision/models/. Never part of `make test`.
train: configure
	@bash scripts/install-deps --train
	bash train/floor_segmenter/run.sh $(BUILD)
