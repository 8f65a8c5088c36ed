# forcelab's two commands: `make compare` (the model comparison) and `make test` (every test).
PRESET ?= release
BUILD  := build/$(PRESET)

.PHONY: all deps configure build test compare fuzz format clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@cmake --preset $(PRESET) >/dev/null

build: configure
	@cmake --build --preset $(PRESET)

test: build
	@ctest --preset $(PRESET)

# Debian's python3 first (the Python module is built for it), else the first that draws figures (matplotlib)
# and has numpy; without one the report says what to install.
PYTHON ?= $(shell for p in /usr/bin/python3 python3; do $$p -c 'import matplotlib, numpy' 2>/dev/null && echo $$p && exit; done; echo python3)

# The comparison report, reports/latest/index.html (FULL=1: 1,048,576 particles, the larger sweep, the maps'
# grid and wcsph's resolution study, reports/resolution.py, too; SIMD=NAME: every run on that SIMD target, as
# forcelab --simd NAME; PLUGINS=a.so:b.so: those model plug-ins too, each as report.py --plugin; MPI=K: the
# sweep's and the stability maps' jobs over K ranks of an mpirun, with the same results). Each
# stage's result is cached in $(BUILD)/report-cache, keyed by the build, the stage's inputs and these
# options; FRESH=1 runs every stage again.
compare: build
	@$(PYTHON) reports/report.py --build $(BUILD) --out reports/latest --size $(if $(FULL),full,default) \
		$(if $(SIMD),--simd $(SIMD)) $(if $(FRESH),--fresh) \
		$(if $(MPI),--ranks $(MPI)) $(foreach p,$(subst :, ,$(PLUGINS)),--plugin $(p))

# The scene parser's fuzzer (fuzz/scene_fuzzer.cpp) for FUZZ_SECONDS: seeds from fuzz/corpus, new inputs kept
# in build/fuzz/corpus, findings written to build/fuzz/findings/.
FUZZ_SECONDS ?= 60
fuzz: deps
	@cmake --preset fuzz >/dev/null
	@cmake --build --preset fuzz --target scene_fuzzer
	@mkdir -p build/fuzz/corpus build/fuzz/findings
	@build/fuzz/fuzz/scene_fuzzer -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=4096 -print_final_stats=1 \
		-artifact_prefix=build/fuzz/findings/ build/fuzz/corpus fuzz/corpus

format:
	@clang-format -i $$(git ls-files '*.h' '*.cpp')

clean:
	@rm -rf build
