# roaduq — build, test, install.  `make` builds every program in cmd/ into
# bin/; `make check` builds and runs every test; `make demo` runs the
# study on the shipped sample data; `make check SAN=1` is the ASan+UBSan
# run.  Dependencies are Debian packages: `make deps`.

VERSION  = 0.1.0
PREFIX  ?= /usr/local
CC      ?= cc
SAN     ?= 0
WERROR  ?= 1

# Debian packages the build needs; the peers the tests compare with and
# the tools some tests use (groff: man pages, clang: fuzzing, time: bench).
DEB_DEPS  = gcc make pkg-config zlib1g-dev libcsv-dev liblapacke-dev \
            libopenblas-dev libsundials-dev libsuitesparse-dev libfftw3-dev \
            librandom123-dev
DEB_PEERS = python3 python3-numpy python3-scipy python3-sklearn \
            r-cran-randomfields groff-base clang time libsimbody-dev g++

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
                -lsundials_sunlinsolklu -lklu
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

.PHONY: all check unit man demo bench fuzz install uninstall clean deps \
        deps-peers depcheck
.SUFFIXES:

all: $(addprefix $(BIN)/,$(PROGS))

$(O)/lib/%.o: lib/%.c $(wildcard lib/*.h)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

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

# libFuzzer target over every road reader and writer (needs clang).
FUZZ_CC ?= clang
FUZZ_SECONDS ?= 60
$(O)/fuzz/fuzz_road: tests/fuzz/fuzz_road.c $(LIBSRC) $(wildcard lib/*.h)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=c11 -g -O1 -D_POSIX_C_SOURCE=200809L \
	    -DRQ_VERSION='"$(VERSION)"' -Ilib -I/usr/include/suitesparse \
	    -fsanitize=fuzzer,address,undefined $< $(LIBSRC) $(LIBS) -o $@

fuzz: $(O)/fuzz/fuzz_road
	@mkdir -p $(O)/fuzz/corpus
	cp tests/fuzz/corpus/* $(O)/fuzz/corpus/
	$(O)/fuzz/fuzz_road -max_total_time=$(FUZZ_SECONDS) -max_len=4096 \
	    $(O)/fuzz/corpus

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
	    2>/dev/null || $(MAKE) --no-print-directory deps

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
	    $(if $(shell command -v $(FUZZ_CC)),$(O)/fuzz/fuzz_road)
	@RQ_BIN=$(BIN) RQ_UNIT=$(O)/tests RQ_BENCH=$(O)/bench RQ_SAN=$(SAN) \
	    RQ_MAN=$(O)/man RQ_FUZZ=$(O)/fuzz sh tests/run.sh

demo:
	@$(MAKE) --no-print-directory depcheck
	@$(MAKE) --no-print-directory all
	@RQ_BIN=$(BIN) sh samples/demo.sh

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
