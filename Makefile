# Breakline build / test / bench entry points.
# Works from a fresh clone with only python3 (>=3.11), g++ and pip:
# cmake and ninja come from PyPI into .venv.

PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
PIP    := $(VPY) -m pip
BUILD  := build
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)
# Extra pip flags, e.g. `make install PIPFLAGS=-v` to see the compiler output.
PIPFLAGS ?=

# Build requirements of pyproject.toml, installed into the venv so that the
# package can be built with --no-build-isolation into the persistent build
# dir build/{wheel_tag} (incremental rebuilds; an isolated build env would
# change paths on every build and force full reconfigures).
BUILD_REQS := "scikit-build-core>=0.11" "nanobind==3.1.0" "cmake>=3.26" "ninja>=1.11"

# Prefer the venv's cmake/ninja/ctest over anything on the system.
export PATH := $(abspath $(VENV))/bin:$(PATH)

CTEST_DIR := $(BUILD)/ctest
CTEST_CONFIGURE := -S core -B $(CTEST_DIR) -G Ninja \
	-DCMAKE_BUILD_TYPE=RelWithDebInfo \
	-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g" \
	-DBLCORE_PYTHON=OFF -DBLCORE_BUILD_TESTS=ON -DBLCORE_SANITIZE=ON -DBLCORE_WERROR=ON
# The divide-and-conquer engine builds on two threads: its tests also run
# under ThreadSanitizer (a separate build; TSan and ASan do not mix).
TSAN_DIR := $(BUILD)/tsan
TSAN_CONFIGURE := -S core -B $(TSAN_DIR) -G Ninja \
	-DCMAKE_BUILD_TYPE=RelWithDebInfo \
	-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
	-DCMAKE_CXX_FLAGS="-fsanitize=thread" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" \
	-DBLCORE_PYTHON=OFF -DBLCORE_BUILD_TESTS=ON

# What make lint checks (each its own target; see the lint section below).
PY_SOURCES  := service api tests bench
CPP_SOURCES := $(sort $(shell find core -name '*.cpp' -o -name '*.hpp'))
LINTS := lint-ruff lint-format lint-types lint-imports lint-compileall lint-clang-format lint-werror

.PHONY: all venv install install-bench ctest pytest test run bench lint $(LINTS) fuzz fuzz-core reliability clean distclean help

all: test

help:
	@echo "make venv      - create .venv with build requirements"
	@echo "make install   - build and install breakline[test] into .venv (non-editable)"
	@echo "make test      - install, lint, then C++ tests (ASan+UBSan, ctest) and the pytest suite"
	@echo "make run       - install, then serve the API with the demo surface (http://127.0.0.1:8000/docs)"
	@echo "make bench     - run bench/run_all.py against Triangle and CGAL, write BENCHMARKS.md"
	@echo "make fuzz      - the reader fuzzer (atheris) for FUZZ_SECONDS (default 300); findings in $(FUZZ_DIR)"
	@echo "make fuzz-core - the core's libFuzzer target (needs clang) for FUZZ_SECONDS"
	@echo "make reliability - the fuzzers for a short budget and the hostile-input/limits tests, with their counts"
	@echo "make lint      - ruff (lint + format check), mypy, import contracts, clang-format check, core -Werror build"
	@echo "make clean     - remove build/ and caches; make distclean also removes .venv and bench/.cache"

venv: $(VENV)/.stamp

$(VENV)/.stamp: Makefile
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install $(BUILD_REQS)
	touch $@

# Non-editable install. pip always rebuilds a local directory; the
# persistent build dir makes that incremental.
install: venv
	$(PIP) install $(PIPFLAGS) --no-build-isolation ".[test]"

# The bench extra's requirements, read from pyproject.toml (avoids a second build).
install-bench: install
	@mkdir -p $(BUILD)
	$(VPY) -c "import tomllib; d = tomllib.load(open('pyproject.toml', 'rb')); print('\n'.join(d['project']['optional-dependencies']['bench']))" > $(BUILD)/bench-requirements.txt
	$(PIP) install -r $(BUILD)/bench-requirements.txt

ctest: venv
	cmake $(CTEST_CONFIGURE)
	cmake --build $(CTEST_DIR) -j $(JOBS)
	ctest --test-dir $(CTEST_DIR) --output-on-failure -j $(JOBS)
	cmake $(TSAN_CONFIGURE)
	cmake --build $(TSAN_DIR) -j $(JOBS) --target test_chew
	TSAN_OPTIONS="halt_on_error=1 exitcode=66" $(TSAN_DIR)/test_chew

pytest: install
	$(VPY) -m pytest

# The sanitizer build of ctest compiles with -Werror too, so make test skips
# lint-werror's separate build (make lint still runs it).
test: install $(filter-out lint-werror,$(LINTS)) ctest
	$(VPY) -m pytest

# Serve the API on $(HOST):$(PORT) with the demo valley loaded into an
# empty $(RUN_DATA) (make run PORT=8080 RUN_DATA=/some/dir).
HOST     ?= 127.0.0.1
PORT     ?= 8000
RUN_DATA ?= $(BUILD)/run-data
run: install
	$(VENV)/bin/breakline serve --demo --host $(HOST) --port $(PORT) --data-dir $(RUN_DATA)

bench: install-bench
	$(VPY) -m bench.run_all

# The linters come with the test extra (make install); each check is its own
# target, so `make -k lint` reports every one. lint-imports reads the packages
# from the source tree (PYTHONPATH), not from the installed copy.

lint: $(LINTS)

lint-ruff: install
	$(VENV)/bin/ruff check $(PY_SOURCES)

lint-format: install
	$(VENV)/bin/ruff format --check $(PY_SOURCES)

lint-types: install
	$(VENV)/bin/mypy

lint-imports: install
	PYTHONPATH=service:api $(VENV)/bin/lint-imports

lint-compileall: venv
	$(VPY) -m compileall -q $(PY_SOURCES)

lint-clang-format: install
	$(VENV)/bin/clang-format --dry-run -Werror $(CPP_SOURCES)

lint-werror: venv
	cmake -S core -B $(BUILD)/lint -G Ninja -DCMAKE_BUILD_TYPE=Release \
		-DBLCORE_PYTHON=OFF -DBLCORE_BUILD_TESTS=ON -DBLCORE_WERROR=ON
	cmake --build $(BUILD)/lint -j $(JOBS)

# Fuzzing. The bounded runs are part of make test (tests/fuzz/test_fuzz_readers.py,
# ctest's fuzz_triangulate); these run the same targets for a time budget.
FUZZ_SECONDS ?= 300
FUZZ_DIR     := $(BUILD)/fuzz
fuzz: install
	@mkdir -p $(FUZZ_DIR)/readers/corpus $(FUZZ_DIR)/readers/artifacts
	$(VPY) tests/fuzz/fuzz_readers.py --seed-corpus $(FUZZ_DIR)/readers/corpus
	@# the log, then its summary: a pipe would hide the fuzzer's exit status (sh has no pipefail)
	$(VPY) tests/fuzz/fuzz_readers.py -max_total_time=$(FUZZ_SECONDS) -timeout=20 -rss_limit_mb=3000 \
		-artifact_prefix=$(FUZZ_DIR)/readers/artifacts/ $(FUZZ_DIR)/readers/corpus > $(FUZZ_DIR)/readers/log 2>&1; \
		status=$$?; grep -v '^INFO: Instrumenting' $(FUZZ_DIR)/readers/log | tail -40; exit $$status

# libFuzzer needs clang; without it, ctest's build of the same file replays
# its corpus and seeded random inputs under ASan/UBSan (make ctest).
CLANGXX ?= clang++
fuzz-core:
	@if ! command -v $(CLANGXX) >/dev/null; then \
		echo "make fuzz-core needs clang (libFuzzer): apt-get install clang, or CLANGXX=/path/to/clang++"; \
		echo "without it, make ctest runs core/tests/fuzz_triangulate.cpp on its corpus and seeded random inputs"; \
		exit 1; fi
	@mkdir -p $(FUZZ_DIR)/core/corpus
	$(CLANGXX) -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -DBLCORE_LIBFUZZER -pthread -Icore/include -Icore/src \
		core/tests/fuzz_triangulate.cpp $(sort $(wildcard core/src/*.cpp core/src/*/*.cpp)) -o $(FUZZ_DIR)/core/fuzz_triangulate
	$(FUZZ_DIR)/core/fuzz_triangulate -max_total_time=$(FUZZ_SECONDS) -artifact_prefix=$(FUZZ_DIR)/core/ $(FUZZ_DIR)/core/corpus

# The figures of RELIABILITY.md that a script produces: the reader fuzzer's
# executions for RELIABILITY_FUZZ_SECONDS, and the pass counts of the
# hostile-input, limits, damaged-file and extreme-coordinate test files.
RELIABILITY_FUZZ_SECONDS ?= 60
reliability: install
	$(MAKE) fuzz FUZZ_SECONDS=$(RELIABILITY_FUZZ_SECONDS) | grep -E 'Done [0-9]+ runs|ERROR|crash'
	$(VPY) -m pytest -q -p no:cacheprovider tests/api/test_hostile_inputs_api.py tests/service/test_cli_hostile.py \
		tests/api/test_limits_api.py tests/api/test_damaged_files_api.py tests/api/test_extreme_coordinates_api.py \
		tests/api/test_schemathesis_api.py tests/fuzz tests/service/test_ring_checks.py \
		tests/api/test_delete_cancels_jobs_api.py | tail -3

clean:
	rm -rf $(BUILD) .pytest_cache .hypothesis .mypy_cache .ruff_cache .import_linter_cache
	find . -name __pycache__ -type d -not -path "./$(VENV)/*" -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) bench/.cache *.egg-info
