# Set-up is part of every target: a fresh clone needs only Python 3.11 and the package registries.
# Only `make test` installs system packages (Chromium, PostgreSQL, as root): `make demo` needs no root.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: install demo test lint bench fuzz clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test,bench,lint]'
	@# numba compiles its kernels once, here, not at a user's first command (cached in __pycache__)
	@scratch=$$(mktemp -d) && $(BIN)/tfgyro demo --quick --out $$scratch/warm > /dev/null 2>&1; rm -rf $$scratch
	touch $(STAMP)

# the test suite's own tools, from Debian's packages (as root; otherwise a note says what to install)
TEST_TOOLS := $(VENV)/.test-tools-stamp
$(TEST_TOOLS): $(STAMP)
	@command -v chromium > /dev/null || { if [ "$$(id -u)" = 0 ]; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) > /dev/null; \
	  else echo "note: Debian's chromium is needed by the report test (apt-get install chromium)"; fi; }
	@{ command -v initdb || ls /usr/lib/postgresql/*/bin/initdb; } > /dev/null 2>&1 || { if [ "$$(id -u)" = 0 ]; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql) > /dev/null; \
	  else echo "note: Debian's postgresql is needed by the store tests (apt-get install postgresql)"; fi; }
	touch $(TEST_TOOLS)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/tfgyro demo --device default --out demo-out --force
	@echo "open demo-out/report.html"

test: $(TEST_TOOLS)
	$(BIN)/python -m pytest
	cmake -S c -B build/c -DTFGCOMP_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug > /dev/null
	cmake --build build/c > /dev/null
	ctest --test-dir build/c --output-on-failure

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks scripts examples
	$(BIN)/mypy

FUZZ_SECONDS ?= 600
fuzz: $(STAMP)
	@command -v clang > /dev/null || { if [ "$$(id -u)" = 0 ]; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang) > /dev/null; \
	  else echo "make fuzz needs clang (apt-get install clang)"; exit 1; fi; }
	mkdir -p build/fuzz/corpus
	clang -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Ic/include \
	  c/fuzz/fuzz_tfgcomp.c c/src/tfgcomp.c -o build/fuzz/fuzz_tfgcomp
	build/fuzz/fuzz_tfgcomp -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 build/fuzz/corpus
	$(BIN)/python -m pytest tests/test_properties.py -p no:cacheprovider -o addopts="" --hypothesis-profile=fuzz -q

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) build src/*.egg-info
