# roaduq — build, test, install.  `make` builds every program in cmd/ into
# bin/; `make check` builds and runs every test; `make demo` runs the
# study on the shipped sample data; `make check SAN=1` is the ASan+UBSan
# run.  Dependencies are Debian packages: `make deps`.

VERSION  = 0.1.0
PREFIX  ?= /usr/local
CC      ?= cc
SAN     ?= 0
WERROR  ?= 1

# Debian packages the build and the study's figures (gnuplot) need; the
# peers the tests compare with and the tools some tests use (groff: man
# pages, clang: fuzzing, time: bench, valgrind: make memcheck).
DEB_DEPS  = gcc make pkg-config zlib1g-dev libcsv-dev liblapacke-dev \
            libopenblas-dev libsundials-dev libsuitesparse-dev libfftw3-dev \
            librandom123-dev gnuplot-nox
DEB_PEERS = python3 python3-numpy python3-scipy python3-sklearn \
            r-cran-randomfields groff-base clang time gnuplot-nox parallel \
            slurm-wlm munge valgrind libsimbody-dev g++

ifeq ($(SAN),1)
O       = build/san
BIN     = build/san/bin
SANFLAGS = -fsanitize=address,undefined -fno-sanitize-recover=undefined \
           -fno-omit-frame-pointer
OPT     = -O1 -g
else
O       = build/rel
BIN     = bin
SANFLAGS =
OPT     = -O2 -g
endif

# pkg-config where a .pc exists; SUNDIALS 6.4, libcsv and KLU ship none.
PKG_CFLAGS := $(shell pkg-config --cflags zlib lapacke openblas fftw3 2>/dev/null)
PKG_LIBS   := $(shell pkg-config --libs zlib lapacke openblas fftw3 2>/dev/null || \
                echo -lz -llapacke -lopenblas -lfftw3)
SUNDIALS_LIBS = -lsundials_ida -lsundials_nvecserial -lsundials_sunmatrixdense \
                -lsundials_sunlinsoldense -lsundials_sunmatrixsparse \
                -lsundials_sunlinsolklu -lklu -lbtf -lamd
WARN    = -Wall -Wextra -Wshadow -Wmissing-prototypes -Wstrict-prototypes \
          -Wpointer-arith -Wformat=2
ifeq ($(WERROR),1)
WARN   += -Werror
endif
ALL_CFLAGS = -std=c11 $(OPT) $(WARN) -D_POSIX_C_SOURCE=200809L -pthread \
             -DRQ_VERSION='"$(VERSION)"' -Ilib -I/usr/include/suitesparse \
             $(PKG_CFLAGS) $(SANFLAGS) $(CFLAGS)
# --as-needed: a program records only the libraries it calls (road-to-rgr,
# ens-stats and mbd-run neither load OpenBLAS nor re-execute for it, cli.c)
ALL_LDFLAGS = -Wl,--as-needed $(SANFLAGS) $(LDFLAGS)
LIBS    = $(PKG_LIBS) -lcsv $(SUNDIALS_LIBS) -lm -pthread

PROGS   = $(patsubst cmd/%.c,%,$(wildcard cmd/*.c))
LIBSRC  = $(wildcard lib/*.c)
LIBOBJ  = $(patsubst lib/%.c,$(O)/lib/%.o,$(LIBSRC))
UNITS   = $(patsubst tests/unit/%.c,%,$(wildcard tests/unit/t_*.c))
BENCHES = $(patsubst bench/%.c,%,$(wildcard bench/*.c))
MAN1    = $(wildcard man/man1/*.1)
MAN5    = $(wildcard man/man5/*.5)
# man pages with the common options spliced in
MANOUT  = $(patsubst man/%,$(O)/man/%,$(MAN1) $(MAN5))

.PHONY: all check unit man demo bench fuzz memcheck install uninstall clean \
        deps deps-peers depcheck study study-density
.SUFFIXES:

all: $(addprefix $(BIN)/,$(PROGS))

$(O)/lib/%.o: lib/%.c $(wildcard lib/*.h)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

# The library's element-wise loops vectorised under GCC: its -O2 cost
# model ("very cheap") leaves scalar every loop that needs a run-time
# overlap check, IDA's vector kernels (lib/mbd_nvec.c) among them.  The
# vector code does the same IEEE operations element by element and GCC
# reorders no floating-point sum without -ffast-math, so the bits are the
# same (the vehicle's outputs, grf-fit's and grf-sample's compared).
# Vehicle on the Belgian road: 2.39 -> 2.20 G instructions (BENCHMARKS.md).
ifneq ($(findstring Free Software Foundation,$(shell $(CC) --version 2>/dev/null)),)
$(O)/lib/%.o: ALL_CFLAGS += -ftree-vectorize -fvect-cost-model=dynamic
endif

$(O)/libroaduq.a: $(LIBOBJ)
	@rm -f $@
	ar rcs $@ $^

$(O)/cmd/%.o: cmd/%.c $(wildcard lib/*.h)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

$(BIN)/%: $(O)/cmd/%.o $(O)/libroaduq.a
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) $< $(O)/libroaduq.a $(LIBS) -o $@

$(O)/tests/%: tests/unit/%.c $(wildcard tests/unit/*.h) $(O)/libroaduq.a
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -Itests/unit -DTOP=\"$(CURDIR)\" $< $(O)/libroaduq.a $(LIBS) \
	    $(ALL_LDFLAGS) -o $@

$(O)/bench/%: bench/%.c $(O)/libroaduq.a
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $< $(O)/libroaduq.a $(LIBS) $(ALL_LDFLAGS) -o $@

unit: $(addprefix $(O)/tests/,$(UNITS))

# libFuzzer targets, one per parser: tests/fuzz/fuzz_<parser>.c, seeds in
# tests/fuzz/corpus/<parser>/ (needs clang).  The library is built once
# with the fuzzer's instrumentation, each target linked against it.
FUZZ_CC ?= clang
FUZZ_SECONDS ?= 60
FUZZ_FLAGS = -max_len=8192 -timeout=30
FUZZERS  = $(patsubst tests/fuzz/%.c,%,$(wildcard tests/fuzz/fuzz_*.c))
FUZZ_SAN = -fsanitize=address,undefined -fno-sanitize-recover=undefined
FUZZ_CFLAGS = -std=c11 -g -O1 -D_POSIX_C_SOURCE=200809L \
              -DRQ_VERSION='"$(VERSION)"' -Ilib -I/usr/include/suitesparse \
              $(PKG_CFLAGS) $(FUZZ_SAN)

$(O)/fuzz/lib/%.o: lib/%.c $(wildcard lib/*.h) tests/fuzz/nocov.txt
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link \
	    -fsanitize-coverage-ignorelist=tests/fuzz/nocov.txt \
	    -fsanitize-ignorelist=tests/fuzz/nocov.txt -c $< -o $@

$(O)/fuzz/libroaduq.a: $(patsubst lib/%.c,$(O)/fuzz/lib/%.o,$(LIBSRC))
	@rm -f $@
	ar rcs $@ $^

$(O)/fuzz/%: tests/fuzz/%.c $(wildcard tests/fuzz/*.h) $(O)/fuzz/libroaduq.a
	$(FUZZ_CC) $(FUZZ_CFLAGS) -Wall -Wextra -fsanitize=fuzzer $< \
	    $(O)/fuzz/libroaduq.a $(LIBS) -o $@

# every target for FUZZ_SECONDS, one after another, each from its seeds
# (copied: libFuzzer adds what it finds to the corpus directory)
fuzz: $(addprefix $(O)/fuzz/,$(FUZZERS))
	@set -e; for f in $(FUZZERS); do \
	    c=$(O)/fuzz/corpus/$${f#fuzz_}; mkdir -p $$c; \
	    cp tests/fuzz/corpus/$${f#fuzz_}/* $$c/; \
	    echo "== $$f ($(FUZZ_SECONDS) s)"; \
	    $(O)/fuzz/$$f -max_total_time=$(FUZZ_SECONDS) $(FUZZ_FLAGS) \
	        -artifact_prefix=$(O)/fuzz/$$f- $$c; \
	done

# valgrind memcheck over the CLI tests: every program is run through a
# wrapper (in $(O)/memcheck/bin, first on PATH) that logs valgrind's
# reports to $(O)/memcheck/log; the unit tests and the fuzz run are left
# out (RQ_UNIT, RQ_FUZZ point nowhere).  Any report fails the target.
# MEMCHECK_LIGHT=1 (the default, and CI's) runs the scripts of
# MEMCHECK_HEAVY natively (tests/cli/lib.sh): under valgrind their fits
# and vehicle runs (man.sh: the man pages' EXAMPLES, real-size runs;
# faults, readme, simbody-peer and study: the vehicle and grf-fit over
# real roads; faults alone took 388 s; rgrd-peer: mile-long roads
# through grf-sample and road-to-rgr, 726 s) would take hours of CPU;
# every program still runs under valgrind in the other scripts (the
# rgrd reader and writer in grf-sample, road-to-rgr and bad-input).
# MEMCHECK_LIGHT=0 runs everything under valgrind.
MEMCHECK_LIGHT ?= 1
MEMCHECK_HEAVY = grf-fit mbd-vehicle man faults readme simbody-peer study rgrd-peer
VALGRIND = valgrind -q --error-exitcode=99 --leak-check=full \
           --errors-for-leak-kinds=definite --show-leak-kinds=definite
memcheck: all unit man $(addprefix $(O)/bench/,$(BENCHES))
	@rm -rf $(O)/memcheck && mkdir -p $(O)/memcheck/bin $(O)/memcheck/log
	@for p in $(PROGS); do \
	    { echo '#!/bin/sh'; \
	      echo ': "$${OPENBLAS_NUM_THREADS:=1}"; export OPENBLAS_NUM_THREADS'; \
	      echo 'exec $(VALGRIND) --log-file=$(CURDIR)/$(O)/memcheck/log/'"$$p"'.%p \'; \
	      echo '    $(CURDIR)/$(BIN)/'"$$p"' "$$@"'; } > $(O)/memcheck/bin/$$p; \
	    chmod +x $(O)/memcheck/bin/$$p; done
	@RQ_BIN=$(O)/memcheck/bin RQ_UNIT=$(O)/memcheck/log RQ_BENCH=$(O)/bench \
	    RQ_SAN=0 RQ_MAN=$(O)/man RQ_FUZZ=$(O)/memcheck/log \
	    RQ_LIGHT=$(MEMCHECK_LIGHT) RQ_HEAVY="$(MEMCHECK_HEAVY)" \
	    RQ_NATIVE=$(CURDIR)/$(BIN) sh tests/run.sh
	@n=$$(find $(O)/memcheck/log -type f -size +0 | wc -l); \
	echo "memcheck: $$(ls $(O)/memcheck/log | wc -l) runs under valgrind, $$n with a report"; \
	if [ "$$n" -gt 0 ]; then \
	    find $(O)/memcheck/log -type f -size +0 -exec sh -c \
	        'echo "== $$1"; head -n 40 "$$1"' sh {} \; ; exit 1; fi

man: $(MANOUT)

$(O)/man/%: man/% man/common-options.man
	@mkdir -p $(@D)
	sed -e '/^\.\\" @COMMON_OPTIONS@$$/r man/common-options.man' \
	    -e '/^\.\\" @COMMON_OPTIONS@$$/d' $< > $@

# A header or library of DEB_DEPS missing?  Then install them first.
DEPCHECK_SRC = '\#include <zlib.h>\n\#include <csv.h>\n\#include <lapacke.h>\n\#include <fftw3.h>\n\#include <ida/ida.h>\n\#include <sunlinsol/sunlinsol_klu.h>\n\#include <Random123/philox.h>\nint main(void){return 0;}\n'
DEPCHECK_LIBS = -lz -lcsv -llapacke -lopenblas -lfftw3 $(SUNDIALS_LIBS) -lm
depcheck:
	@printf $(DEPCHECK_SRC) | $(CC) -I/usr/include/suitesparse -x c - \
	    -o /dev/null $(DEPCHECK_LIBS) \
	    2>/dev/null && command -v gnuplot > /dev/null || \
	    $(MAKE) --no-print-directory deps

deps:
	@if [ "$$(id -u)" = 0 ]; then \
	    apt-get update && \
	    apt-get install -y --no-install-recommends $(DEB_DEPS); \
	else \
	    echo "roaduq needs Debian packages; run:"; \
	    echo "  sudo apt-get install -y --no-install-recommends $(DEB_DEPS)"; \
	    exit 1; \
	fi

deps-peers:
	@if [ "$$(id -u)" = 0 ]; then \
	    apt-get install -y --no-install-recommends $(DEB_PEERS); \
	else \
	    echo "the peers the tests compare with; run:"; \
	    echo "  sudo apt-get install -y --no-install-recommends $(DEB_PEERS)"; \
	fi

check:
	@$(MAKE) --no-print-directory depcheck
	@$(MAKE) --no-print-directory all unit man \
	    $(addprefix $(O)/bench/,$(BENCHES)) \
	    $(if $(shell command -v $(FUZZ_CC)),$(addprefix $(O)/fuzz/,$(FUZZERS)))
	@RQ_BIN=$(BIN) RQ_UNIT=$(O)/tests RQ_BENCH=$(O)/bench RQ_SAN=$(SAN) \
	    RQ_MAN=$(O)/man RQ_FUZZ=$(O)/fuzz sh tests/run.sh

demo:
	@$(MAKE) --no-print-directory depcheck
	@$(MAKE) --no-print-directory all
	@RQ_BIN=$(BIN) sh samples/demo.sh

# The paper's study on the shipped Belgian block (samples/study/Makefile;
# its variables, e.g. `make study RUNS=50 SCHEDULER=parallel`, pass through).
study:
	@$(MAKE) --no-print-directory depcheck
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory -f samples/study/Makefile BIN=$(BIN)
	@echo "study: $${OUT:-out/study}/report.html"

study-density:
	@$(MAKE) --no-print-directory depcheck
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory -f samples/study/Makefile BIN=$(BIN) study-density

bench:
	@$(MAKE) --no-print-directory all $(addprefix $(O)/bench/,$(BENCHES))
	@RQ_BIN=$(BIN) RQ_BENCH=$(O)/bench BENCH="$(BENCH)" sh bench/run.sh

install: all man
	mkdir -p $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1 \
	    $(DESTDIR)$(PREFIX)/share/man/man5
	cp $(addprefix $(BIN)/,$(PROGS)) $(DESTDIR)$(PREFIX)/bin/
	cp $(patsubst man/%,$(O)/man/%,$(MAN1)) $(DESTDIR)$(PREFIX)/share/man/man1/
	cp $(patsubst man/%,$(O)/man/%,$(MAN5)) $(DESTDIR)$(PREFIX)/share/man/man5/

uninstall:
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/bin/,$(PROGS))
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/share/man/man1/,$(notdir $(MAN1)))
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/share/man/man5/,$(notdir $(MAN5)))

clean:
	rm -rf build bin out
