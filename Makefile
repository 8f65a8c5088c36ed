# forcelab's two commands: `make compare` (the model comparison) and `make test` (every test).
PRESET ?= release
BUILD  := build/$(PRESET)

.PHONY: all deps configure build test compare format clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@cmake --preset $(PRESET) >/dev/null

build: configure
	@cmake --build --preset $(PRESET)

test: build
	@ctest --preset $(PRESET)

# The first python3 that can draw figures (matplotlib), else the first python3 (tables only).
PYTHON ?= $(shell for p in python3 /usr/bin/python3; do $$p -c 'import matplotlib' 2>/dev/null && echo $$p && exit; done; echo python3)

compare: build
	@$(PYTHON) reports/compare.py --forcelab $(BUILD)/apps/forcelab --out reports/latest
	@$(BUILD)/apps/forcelab sweep --out reports/latest/sweep.csv
	@$(PYTHON) reports/work_precision.py reports/latest/sweep.csv --out reports/latest

format:
	@clang-format -i $$(git ls-files '*.h' '*.cpp')

clean:
	@rm -rf build
