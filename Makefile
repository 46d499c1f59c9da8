# ripples - build, test and benchmark.
#   make                      build ./ripples (-O2, OpenMP)
#   make check                unit + invariant + statistical + CLI tests, again under
#                             ASan+UBSan, and the parallel tests under TSan
#   make check-fast           the tests once, without the sanitizer pass
#   make check-tsan           the parallel tests under ThreadSanitizer
#   make bench                the benchmark harness (ripples bench)
#   make float                ./ripples-float: heights stored as float (-DRIPPLES_FLOAT,
#                             in build-float); arithmetic stays double
#   make video RUN=DIR        a run's frames as a video (needs ffmpeg)
#   make fuzz FUZZ_SECONDS=N  each libFuzzer target of tests/fuzz/ for N s (clang,
#                             ASan+UBSan, in build-fuzz; docs/testing.md)
# Knobs: CC, OPT (-O2), OPENMP (1), SANITIZE (address,undefined | thread), BUILD (build dir).

CC       ?= gcc
OPT      ?= -O2
OPENMP   ?= 1
SANITIZE ?=
BUILD    ?= build

STD      := -std=c11 -D_POSIX_C_SOURCE=200809L
WARN     := -Wall -Wextra -pedantic
CPPFLAGS += -Iinclude
LDLIBS   := -lpng -lz -lgsl -lgslcblas -lm

ifeq ($(OPENMP),1)
  OMPFLAGS := -fopenmp
endif
ifneq ($(SANITIZE),)
  OPT      := -O1
  # a sanitizer report stops the program, so that the test it happens in fails
  SANFLAGS := -fsanitize=$(SANITIZE) -fno-sanitize-recover=all -fno-omit-frame-pointer -g
endif

ALL_CFLAGS := $(STD) $(OPT) $(WARN) $(OMPFLAGS) $(SANFLAGS) $(CFLAGS)
COMMIT     := $(shell git describe --always --dirty 2>/dev/null || echo unknown)

SRC  := $(filter-out src/main.c,$(wildcard src/*.c))
OBJ  := $(SRC:src/%.c=$(BUILD)/%.o)
HDR  := $(wildcard include/*.h)
TESTS := $(BUILD)/test_model $(BUILD)/test_io $(BUILD)/test_stats $(BUILD)/test_analysis $(BUILD)/test_fit $(BUILD)/test_render $(BUILD)/test_capture \
         $(BUILD)/test_crests $(BUILD)/test_plot \
         $(BUILD)/test_accuracy

.PHONY: all check check-fast check-tsan san-tests tsan-tests float float-tests bench video clean tests FORCE \
        fuzz fuzz-build fuzz-maybe

all: ripples

# the top-level ./ripples is the default (unsanitized) build
ripples: $(BUILD)/ripples
	cp $< $@.tmp && mv -f $@.tmp $@

$(BUILD)/ripples: $(BUILD)/main.o $(OBJ)
	$(CC) $(ALL_CFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD)/%.o: src/%.c $(HDR) | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(CPPFLAGS) -c -o $@ $<

# version.o records the flags and commit of this very build
$(BUILD)/version.o: src/version.c FORCE | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(CPPFLAGS) -DRIPPLES_CFLAGS='"$(ALL_CFLAGS)"' \
	  -DRIPPLES_COMMIT='"$(COMMIT)"' -c -o $@ $<

$(BUILD)/test_%: tests/test_%.c tests/harness.h $(OBJ) $(HDR) | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(CPPFLAGS) -Itests -o $@ $< $(OBJ) $(LDLIBS)

$(BUILD):
	mkdir -p $@

tests: $(BUILD)/ripples $(TESTS)

check-fast: tests
	tests/run.sh $(BUILD)

# ThreadSanitizer needs an instrumented OpenMP runtime: clang's libomp carries
# TSan annotations, Debian's libgomp does not (its futex barriers are invisible
# to TSan, which then reports every read after a parallel region as a race).
tsan-tests:
	$(MAKE) CC=clang BUILD=build-tsan SANITIZE=thread OPENMP=0 CFLAGS=-fopenmp=libomp tests

san-tests:
	$(MAKE) BUILD=build-san SANITIZE=address,undefined,float-cast-overflow tests

check: tests san-tests tsan-tests float-tests fuzz-maybe
	tests/check.sh

# libFuzzer targets (tests/fuzz/): clang only, the library objects built with
# coverage (fuzzer-no-link) and ASan+UBSan, no OpenMP (the parsers use none)
FUZZ_TARGETS := config npy sweep
FUZZ_SECONDS ?= 20
FUZZ_SAN     := fuzzer-no-link,address,undefined,float-cast-overflow

$(BUILD)/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/fuzz_util.h $(OBJ) $(HDR) | $(BUILD)
	$(CC) $(ALL_CFLAGS) -fsanitize=fuzzer $(CPPFLAGS) -Itests/fuzz -o $@ $< $(OBJ) $(LDLIBS)

fuzz-build:
	$(MAKE) CC=clang BUILD=build-fuzz OPENMP=0 SANITIZE=$(FUZZ_SAN) CFLAGS=-Wno-unknown-pragmas \
	  $(FUZZ_TARGETS:%=build-fuzz/fuzz_%)

# the targets when clang can link libFuzzer; "skipped" otherwise (make check)
fuzz-maybe:
	@if tests/fuzz/run.sh --have-libfuzzer; then $(MAKE) fuzz-build; \
	  else echo "fuzz: skipped (no clang with libFuzzer; tools/deps.sh installs it)"; fi

fuzz: fuzz-build
	tests/fuzz/run.sh $(FUZZ_SECONDS) build-fuzz

check-tsan: tsan-tests
	RIPPLES_SANITIZED=1 TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1" \
	  build-tsan/test_model parallel

# the single-precision build: its own build folder (every object differs)
float:
	$(MAKE) BUILD=build-float CFLAGS="$(CFLAGS) -DRIPPLES_FLOAT" build-float/ripples
	cp build-float/ripples ripples-float.tmp && mv -f ripples-float.tmp ripples-float

float-tests: float
	$(MAKE) BUILD=build-float CFLAGS="$(CFLAGS) -DRIPPLES_FLOAT" build-float/test_model \
	  build-float/test_float

bench: ripples
	./ripples bench

# make video RUN=runs/default: the run's frames as an H.264 video (tools/video.sh)
video:
	@test -n "$(RUN)" || { echo "usage: make video RUN=RUNDIR" >&2; exit 2; }
	sh tools/video.sh $(RUN)

clean:
	rm -rf build build-san build-tsan build-float build-fuzz ripples ripples-float

FORCE:
