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

compare: build
	@python3 reports/compare.py --forcelab $(BUILD)/apps/forcelab --out reports/latest

format:
	@clang-format -i $$(git ls-files '*.h' '*.cpp')

clean:
	@rm -rf build
