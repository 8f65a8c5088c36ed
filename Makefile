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

# The first python3 that can draw figures (matplotlib); without one the report says what to install.
PYTHON ?= $(shell for p in python3 /usr/bin/python3; do $$p -c 'import matplotlib' 2>/dev/null && echo $$p && exit; done; echo python3)

# The comparison report, reports/latest/index.html (FULL=1: 1,048,576 particles and the larger sweep too;
# SIMD=NAME: every run on that SIMD target, as forcelab --simd NAME; PLUGINS=a.so:b.so: those model plug-ins
# too, each as report.py --plugin).
compare: build
	@$(PYTHON) reports/report.py --build $(BUILD) --out reports/latest --size $(if $(FULL),full,default) \
		$(if $(SIMD),--simd $(SIMD)) $(foreach p,$(subst :, ,$(PLUGINS)),--plugin $(p))

format:
	@clang-format -i $$(git ls-files '*.h' '*.cpp')

clean:
	@rm -rf build
