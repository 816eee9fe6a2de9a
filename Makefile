# dsc — top-level entry points. `make demo` and `make test` each do the whole set-up.
BUILD ?= build
JOBS  ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release -DDSC_BUILD_PYTHON=ON
# The torch-free library and CLI (describe, unverified loop, eval --input): no LibTorch, Embree,
# cairo, FAISS, Open3D, Ceres, Cyclone DDS. `make test` builds it too and checks that it gives the full
# build's bytes.
LIGHT_FLAGS ?= -DDSC_BUILD_TRAINING=OFF -DDSC_BUILD_SIMULATOR=OFF -DDSC_BUILD_PLOTS=OFF \
               -DDSC_WITH_FAISS=OFF -DDSC_WITH_OPEN3D=OFF -DDSC_WITH_CERES=OFF \
               -DDSC_BUILD_TESTS=OFF -DDSC_BUILD_BENCH=OFF -DDSC_BUILD_PYTHON=OFF -DDSC_WITH_ROS2_DDS=OFF

FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 20

.PHONY: setup configure build light test demo bench install fuzz fuzz-run clean

setup:
	./scripts/setup.sh

configure: setup
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

light: setup
	cmake -S . -B $(BUILD)/light $(CMAKE_FLAGS) $(LIGHT_FLAGS)
	cmake --build $(BUILD)/light -j $(JOBS)

test: build light
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# make install PREFIX=/opt/dsc
PREFIX ?= /usr/local
install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

demo: build
	./scripts/demo.sh $(BUILD)

bench: build
	for b in $(BUILD)/bench/bench_*; do $$b; done

# libFuzzer harnesses (fuzz/) with ASan + UBSan, in their own clang build tree.
fuzz: setup
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DDSC_FUZZ=ON -DDSC_BUILD_TESTS=OFF -DDSC_BUILD_BENCH=OFF \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build $(FUZZ_BUILD) --target fuzz_all -j $(JOBS)

# Each harness for FUZZ_SECONDS; fails on any finding (what CI runs).
fuzz-run: fuzz
	./scripts/fuzz.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD) $(FUZZ_BUILD)
