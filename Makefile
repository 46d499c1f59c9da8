# ripples - build, test and benchmark.
#   make                      build ./ripples (-O2, OpenMP) and the library (make lib)
#   make check                unit + invariant + statistical + CLI tests, again under
#                             ASan+UBSan, and the parallel tests under TSan
#   make check-fast           the tests once, without the sanitizer pass
#   make check-tsan           the parallel tests and the sampler under ThreadSanitizer
#   make check-layers         no source includes a header of a higher layer
#                             (tools/check-layers.sh; README.md, "Layout")
#   make bench                the benchmark harness (ripples bench)
#   make float                ./ripples-float: heights stored as float (-DRIPPLES_FLOAT,
#                             in build-float); arithmetic stays double
#   make video RUN=DIR        a run's frames as a video (needs ffmpeg)
#   make lib                  build/libripples.a and build/libripples.so (the C API of
#                             include/ripples.h; docs/library.md)
#   make install              the binary, the libraries, ripples.h, ripples.pc, the man
#                             page ripples.1 and the Python module under $(DESTDIR)$(PREFIX)
#                             (PREFIX /usr/local)
#   make fuzz FUZZ_SECONDS=N  each libFuzzer target of tests/fuzz/ for N s (clang,
#                             ASan+UBSan, in build-fuzz; docs/testing.md)
# Knobs: CC, OPT (-O2), OPENMP (1), SANITIZE (address,undefined | thread), BUILD (build dir),
#        PREFIX, DESTDIR.

CC       ?= gcc
OPT      ?= -O2
OPENMP   ?= 1
SANITIZE ?=
BUILD    ?= build

STD      := -std=c11 -D_POSIX_C_SOURCE=200809L
WARN     := -Wall -Wextra -pedantic
# the layers of src/, lowest first: each uses only the ones before it
# (tools/check-layers.sh); internal headers sit beside their sources
LAYERS   := base engine analysis io lib cli
CPPFLAGS += -Iinclude $(LAYERS:%=-Isrc/%)
# every object and test lists the headers it includes (build/*/*.d), so that a
# header change rebuilds what uses it and nothing else
DEPFLAGS := -MMD -MP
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

# objects keep their layer's folder: build/engine/lattice.o, build/pic/engine/lattice.o
SRC  := $(filter-out src/cli/main.c,$(foreach l,$(LAYERS),$(wildcard src/$(l)/*.c)))
OBJ  := $(SRC:src/%.c=$(BUILD)/%.o)
PIC_OBJ := $(SRC:src/%.c=$(BUILD)/pic/%.o)
TESTS := $(BUILD)/test_model $(BUILD)/test_io $(BUILD)/test_stats $(BUILD)/test_analysis $(BUILD)/test_fit $(BUILD)/test_render $(BUILD)/test_capture \
         $(BUILD)/test_crests $(BUILD)/test_crests_window $(BUILD)/test_crests_row $(BUILD)/test_plot \
         $(BUILD)/test_accuracy $(BUILD)/test_lib $(BUILD)/test_reference $(BUILD)/test_cli

# the library: soname libripples.so.MAJOR, MAJOR.MINOR.PATCH from version.h
VERSION  := $(shell sed -n 's/^\#define RIPPLES_VERSION "\(.*\)"/\1/p' src/base/version.h)
SOMAJOR  := $(firstword $(subst ., ,$(VERSION)))
SONAME   := libripples.so.$(SOMAJOR)
LIBS     := $(BUILD)/libripples.a $(BUILD)/libripples.so
PREFIX   ?= /usr/local
DESTDIR  ?=
# the Python module, where python/ripples/_lib.py finds PREFIX/lib from
PYDIR    := $(PREFIX)/lib/python3/dist-packages

.PHONY: all check check-fast check-tsan san-tests tsan-tests float float-tests bench video clean tests \
        lib install fuzz fuzz-build fuzz-maybe check-layers FORCE

# the library is built with the binary: both carry this build's commit, and a
# checkpoint is read only by the build that wrote it
all: ripples lib

# the top-level ./ripples is the default (unsanitized) build
ripples: $(BUILD)/ripples
	cp $< $@.tmp && mv -f $@.tmp $@

$(BUILD)/ripples: $(BUILD)/cli/main.o $(OBJ)
	$(CC) $(ALL_CFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD)/%.o: src/%.c
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(CPPFLAGS) $(DEPFLAGS) -c -o $@ $<

# version.o records the flags and commit of this very build
$(BUILD)/base/version.o: src/base/version.c FORCE
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(CPPFLAGS) $(DEPFLAGS) -DRIPPLES_CFLAGS='"$(ALL_CFLAGS)"' \
	  -DRIPPLES_COMMIT='"$(COMMIT)"' -c -o $@ $<

# The library's objects: position-independent, every symbol hidden but the
# API's (RIPPLES_API in ripples.h).  Its version.o reports the flags of the
# objects of ./ripples, so that a checkpoint one writes the other reads (PIC
# changes no result).
$(BUILD)/pic/%.o: src/%.c
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -fPIC -fvisibility=hidden $(CPPFLAGS) $(DEPFLAGS) -c -o $@ $<

$(BUILD)/pic/base/version.o: src/base/version.c FORCE
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -fPIC -fvisibility=hidden $(CPPFLAGS) $(DEPFLAGS) \
	  -DRIPPLES_CFLAGS='"$(ALL_CFLAGS)"' -DRIPPLES_COMMIT='"$(COMMIT)"' -c -o $@ $<

lib: $(LIBS)

$(BUILD)/libripples.so: $(PIC_OBJ)
	$(CC) $(ALL_CFLAGS) -shared -Wl,-soname,$(SONAME) -o $@.$(VERSION) $^ $(LDLIBS)
	ln -sf libripples.so.$(VERSION) $(BUILD)/$(SONAME)
	ln -sf $(SONAME) $@

# one relocatable object in which only the API's symbols stay global, so
# that a static client's own names never clash with the engine's
$(BUILD)/libripples.a: $(PIC_OBJ)
	ld -r -o $(BUILD)/pic/libripples-all.o $^
	nm -g --defined-only $(BUILD)/pic/lib/api.o | awk '{print $$3}' >$(BUILD)/pic/api.syms
	objcopy --keep-global-symbols=$(BUILD)/pic/api.syms $(BUILD)/pic/libripples-all.o
	rm -f $@ && ar rcs $@ $(BUILD)/pic/libripples-all.o

# the man page, generated from the key table by the binary itself
$(BUILD)/ripples.1: $(BUILD)/ripples
	$(BUILD)/ripples man >$@.tmp && mv -f $@.tmp $@

# ripples.pc is written by each install: it names the PREFIX of that install
install: $(BUILD)/ripples $(LIBS) $(BUILD)/ripples.1
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/lib/pkgconfig \
	  $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/share/man/man1
	install -m 755 $(BUILD)/ripples $(DESTDIR)$(PREFIX)/bin/ripples
	install -m 644 $(BUILD)/libripples.a $(DESTDIR)$(PREFIX)/lib/libripples.a
	install -m 755 $(BUILD)/libripples.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/
	ln -sf libripples.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/$(SONAME)
	ln -sf $(SONAME) $(DESTDIR)$(PREFIX)/lib/libripples.so
	install -m 644 include/ripples.h $(DESTDIR)$(PREFIX)/include/ripples.h
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(VERSION)|' -e 's|@LIBS@|$(LDLIBS) $(OMPFLAGS)|' \
	  tools/ripples.pc.in >$(DESTDIR)$(PREFIX)/lib/pkgconfig/ripples.pc
	install -m 644 $(BUILD)/ripples.1 $(DESTDIR)$(PREFIX)/share/man/man1/ripples.1
	install -d $(DESTDIR)$(PYDIR)/ripples
	install -m 644 python/ripples/*.py $(DESTDIR)$(PYDIR)/ripples/

$(BUILD)/test_%: tests/test_%.c tests/harness.h $(OBJ) | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(CPPFLAGS) $(DEPFLAGS) -Itests -o $@ $< $(OBJ) $(LDLIBS)

$(BUILD) $(BUILD)/pic:
	mkdir -p $@

-include $(wildcard $(BUILD)/*.d $(BUILD)/*/*.d $(BUILD)/pic/*/*.d)

# the default build also makes the libraries: the Python and install tests use them
tests: $(BUILD)/ripples $(TESTS) $(if $(SANITIZE),,$(LIBS))

check-fast: tests
	tests/run.sh $(BUILD)

# fails on an include of a header from a higher layer (tests/run.sh runs it too)
check-layers:
	tools/check-layers.sh src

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
# every tests/fuzz/fuzz_NAME.c is a target (tests/fuzz/run.sh runs the same list)
FUZZ_TARGETS := $(patsubst tests/fuzz/fuzz_%.c,%,$(wildcard tests/fuzz/fuzz_*.c))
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
	RIPPLES_SANITIZED=1 TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1" \
	  build-tsan/test_analysis sampler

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
