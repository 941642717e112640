# The two set-up commands (README): `make run` and `make test`. Both install whatever Debian
# packages are missing (tools/install-deps.sh), configure and build, then run.
BUILD_DIR ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=
FUZZ_SECONDS ?= 45
# The readers make fuzz runs, FUZZ_SECONDS each: tests/fuzz/fuzz_NAME.cpp with NAME.dict.
FUZZ_TARGETS = deck scenario oem spk

.PHONY: all deps configure build run test python python-test bench bench-python sanitize fuzz tidy format lint clean

all: build

deps:
	@tools/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# Builds only the CLI, quietly (the build's output is in BUILD_DIR/run-build.log, shown on failure),
# then prints the report.
run: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target starhorizon_cli >$(BUILD_DIR)/run-build.log 2>&1 || \
		{ tail -n 40 $(BUILD_DIR)/run-build.log; echo "make run: the build failed (all of it: $(BUILD_DIR)/run-build.log)"; exit 1; }
	@$(BUILD_DIR)/bin/starhorizon process data/decks/apollo8-translunar.deck

# Every test: the C++ tests (CTest), then the Python package's (python-test).
test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)
	@$(MAKE) --no-print-directory python-test

# The Python package (README, "Python"): a virtual environment of the project's own in
# BUILD_DIR/venv, the package built into it by `pip install .` (the CMake build kept in
# BUILD_DIR/python, so a second run only rebuilds what changed; the module linked with the
# library's objects from the Release build, python/CMakeLists.txt), then its pytest suite with the
# C++ build's CLI to compare against and headless Chromium for the HTML page.
PYTHON ?= python3
VENV := $(abspath $(BUILD_DIR))/venv
python: configure
	@tools/install-deps.sh --python
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target starhorizon_python_archive >$(BUILD_DIR)/python-archive.log 2>&1 || \
		{ tail -n 40 $(BUILD_DIR)/python-archive.log; echo "make python: the library's build failed (all of it: $(BUILD_DIR)/python-archive.log)"; exit 1; }
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	@$(VENV)/bin/python -m pip install -q --disable-pip-version-check --upgrade pip
	@CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(VENV)/bin/python -m pip install -q --disable-pip-version-check \
		-Cbuild-dir=$(abspath $(BUILD_DIR))/python \
		-Ccmake.define.STARHORIZON_PREBUILT_ARCHIVE=$(abspath $(BUILD_DIR))/lib/libstarhorizon_python_archive.a ".[test]" >$(abspath $(BUILD_DIR))/python-build.log 2>&1 || \
		{ tail -n 40 $(abspath $(BUILD_DIR))/python-build.log; echo "make python: pip install failed (all of it: $(BUILD_DIR)/python-build.log)"; exit 1; }

python-test: build python
	@cd $(BUILD_DIR) && STARHORIZON_CLI=$(abspath $(BUILD_DIR))/bin/starhorizon STARHORIZON_REQUIRE_BROWSER=1 \
		$(VENV)/bin/python -m pytest -q -p no:cacheprovider $(CURDIR)/python/tests

# Rewrite the golden outputs (tests/golden/: reports, JSON, Monte Carlo, plans) on purpose, after
# a deliberate change of the results.
golden: build
	@STARHORIZON_UPDATE_GOLDEN=1 $(BUILD_DIR)/bin/test_outputs --gtest_filter='Regression.*' >/dev/null
	@echo "golden: tests/golden/ rewritten; git diff shows what changed"

# The Python binding's overhead against the same work in C++ (README, "Benchmarks").
bench-python: build python
	@$(VENV)/bin/python bench/bench_python.py --build $(BUILD_DIR)

# Every benchmark of bench/ (README, "Benchmarks").
bench: build
	@for b in geometry ephemeris predictor processor analysis onboard startup; do \
		$(BUILD_DIR)/bin/bench_$$b --benchmark_min_time=0.5 || exit 1; \
	done

# The sanitizers' build, build-asan: clang, Debug at -O1 with line tables (the sanitizers' stack
# traces name file and line; full -g made the files a fifth slower to compile), AddressSanitizer +
# UndefinedBehaviorSanitizer, every test. The same build makes the readers' libFuzzer targets
# (`make fuzz`): its code is also instrumented for the fuzzers' coverage, which the tests ignore.
# clang and -O1, not GCC and -O0: GCC compiles the sanitized library three times slower (a file of
# 176 s and 2.6 GB with GCC takes 53 s with clang), and at -O1 the tests run in two minutes, not 25.
# The tests' own code (but the geometry tests', which run the header-only core) compiles at -O0
# (tests/CMakeLists.txt): their files compile in 40 % less time, and they still run in minutes.
ASAN_CONFIGURE = CC=clang CXX=clang++ cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -gline-tables-only" \
	-DSTARHORIZON_SANITIZE=ON -DSTARHORIZON_FUZZ=ON -DSTARHORIZON_BUILD_BENCH=OFF >/dev/null
sanitize: deps
	@tools/install-deps.sh --fuzz
	@$(ASAN_CONFIGURE)
	@cmake --build build-asan -j $(JOBS)
	@cd build-asan && ctest --output-on-failure -j $(JOBS)

# The readers' libFuzzer targets (FUZZ_TARGETS: the deck, scenario, OEM and SPK trajectory
# readers), built in build-asan (above: ASan + UBSan), each seeded from the test inputs and run
# for FUZZ_SECONDS. New inputs are kept in build-asan/fuzz/corpus-NAME and the output in
# build-asan/fuzz/NAME.log; a finding stops it with the input saved as build-asan/fuzz/crash-*
# (or leak-*, timeout-*) and the end of the log printed. Inputs up to 4096 bytes, an SPK file's up
# to 12288 (its seeds, the SPICE-written files of tests/data/spk/, are 6-10 KB).
fuzz: deps
	@tools/install-deps.sh --fuzz
	@$(ASAN_CONFIGURE)
	@mkdir -p build-asan/fuzz
	@cmake --build build-asan -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_TARGETS)) >build-asan/fuzz/build.log 2>&1 || \
		{ tail -n 40 build-asan/fuzz/build.log; exit 1; }
	@for name in $(FUZZ_TARGETS); do rm -rf build-asan/fuzz/seeds-$$name; mkdir -p build-asan/fuzz/seeds-$$name build-asan/fuzz/corpus-$$name; done
	@cp tests/decks/good/*.deck tests/decks/bad/*.deck build-asan/fuzz/seeds-deck/
	@cp data/scenarios/*.json tests/scenarios/bad/*.json build-asan/fuzz/seeds-scenario/
	@cp tests/fuzz/seeds/oem/*.oem build-asan/fuzz/seeds-oem/
	@cp tests/data/spk/*.bsp build-asan/fuzz/seeds-spk/
	@for name in $(FUZZ_TARGETS); do \
		max_len=4096; [ $$name = spk ] && max_len=12288; \
		cd build-asan/fuzz && if ../bin/fuzz_$$name -max_total_time=$(FUZZ_SECONDS) -max_len=$$max_len -timeout=10 \
			-dict=../../tests/fuzz/$$name.dict -print_final_stats=1 corpus-$$name seeds-$$name >$$name.log 2>&1; then \
			echo "fuzz_$$name:"; grep -E '^(Done|stat::(number_of_executed_units|new_units_added|peak_rss_mb))' $$name.log; \
		else \
			tail -n 60 $$name.log; echo "fuzz: a finding in fuzz_$$name; the input is in build-asan/fuzz/ (crash-*, leak-*, timeout-*)"; \
			exit 1; \
		fi; cd ../..; \
	done

# clang-tidy over the project's sources (clang-tidy 22: tools/install-deps.sh --lint).
RUN_CLANG_TIDY = run-clang-tidy-22 -clang-tidy-binary clang-tidy-22
tidy: configure
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
	@$(RUN_CLANG_TIDY) -quiet -p $(BUILD_DIR) '$(CURDIR)/(src|apps|include|bench|tests)/'

format:
	@clang-format -i $$(git ls-files '*.cpp' '*.hpp')

# CI's style checks: every source formatted as .clang-format says, and no clang-tidy finding
# (.clang-tidy's curated checks, as errors). Needs clang-format and clang-tidy
# (tools/install-deps.sh --lint).
lint: configure
	@clang-format --dry-run --Werror $$(git ls-files '*.cpp' '*.hpp')
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
	@$(RUN_CLANG_TIDY) -quiet -p $(BUILD_DIR) '$(CURDIR)/(src|apps|bench|examples)/' >$(BUILD_DIR)/tidy.log 2>&1; \
		if grep -qE '(warning|error): ' $(BUILD_DIR)/tidy.log; then \
			grep -E '(warning|error): ' $(BUILD_DIR)/tidy.log | sort -u | head -n 60; \
			echo "lint: clang-tidy findings (all: $(BUILD_DIR)/tidy.log)"; exit 1; \
		fi
	@echo "lint: formatted, no clang-tidy finding"

clean:
	@rm -rf $(BUILD_DIR) build-asan
