# Conveniences over dev.sh and the CMake presets; dev.sh stays the one entry point for set-up,
# builds and tests (the README's commands).
#   make test      every test suite (./dev.sh test)
#   make bench     the benchmarks (./dev.sh bench)
#   make fuzz      build the libFuzzer targets (fuzz preset, clang) and fuzz for FUZZ_SECONDS
#   make format    clang-format every tracked C++ file in place
#   make lint      clang-tidy over the tracked C++ sources (needs a configured build/PRESET)
PRESET ?= release
FUZZ_SECONDS ?= 60
FUZZ_DIR := build/fuzz
CXX_FILES = $(shell git ls-files '*.cpp' '*.hpp')
CXX_SOURCES = $(shell git ls-files '*.cpp')

.PHONY: test bench fuzz format lint

test:
	./dev.sh test

bench:
	./dev.sh bench

fuzz:
	./dev.sh setup build,fuzz
	cmake --preset fuzz
	cmake --build --preset fuzz --target mantafsi_fuzz_http
	mkdir -p $(FUZZ_DIR)/corpus-http $(FUZZ_DIR)/artifacts
	$(FUZZ_DIR)/server/service/mantafsi_fuzz_http -max_total_time=$(FUZZ_SECONDS) \
		-max_len=65536 -artifact_prefix=$(FUZZ_DIR)/artifacts/ $(FUZZ_DIR)/corpus-http server/http/fuzz/corpus

format:
	clang-format -i $(CXX_FILES)

lint:
	run-clang-tidy -quiet -p build/$(PRESET) $(CXX_SOURCES)
