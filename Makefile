# petzval - lens design and stray-light analysis.
# One Makefile. Targets: deps all test check check-docs check-cmds check-install bench fuzz
# corpus install demo clean.

# ---- settings you may change -------------------------------------------------
PREFIX    ?= /usr/local
CC        ?= cc
CXX       ?= c++
OPT       ?= -O2 -g
SANITIZE  ?=
WERROR    ?=
BUILD     ?= build
CERES_CFLAGS ?= -isystem /usr/include/eigen3
CERES_LIBS   ?= -lceres -lglog
EMBREE_LIBS  ?= -lembree3
EXR_CFLAGS   ?= $(shell pkg-config --cflags OpenEXR 2>/dev/null)
EXR_LIBS     ?= $(shell pkg-config --libs OpenEXR 2>/dev/null)
CJSON_LIBS   ?= -lcjson
PLPLOT_CFLAGS ?= $(shell pkg-config --cflags plplot 2>/dev/null)
PLPLOT_LIBS   ?= $(shell pkg-config --libs plplot 2>/dev/null)
CRITERION_LIBS ?= -lcriterion
ASSIMP_LIBS  ?= -lassimp
PNG_CFLAGS   ?= $(shell pkg-config --cflags libpng 2>/dev/null)
PNG_LIBS     ?= $(shell pkg-config --libs libpng 2>/dev/null || echo -lpng)
# Open MPI for `mpirun petzval stray` (only src/cli/stray_mpi.c and the binary);
# without mpicc the binary runs one process. MPI= builds without it.
MPI_CFLAGS   ?= $(shell mpicc --showme:compile 2>/dev/null)
MPI_LIBS     ?= $(shell mpicc --showme:link 2>/dev/null)
# ---- end of settings ----------------------------------------------------------

VERSION := $(shell sed -n 's/.*PZ_VERSION_STRING "\(.*\)"/\1/p' src/core/version.h)
# Warnings for C and C++ alike, then the C-only ones; the C++ shim gets the first set.
WARN_ALL := -Wall -Wextra -Wshadow -Wpointer-arith -Wcast-align -Wwrite-strings -Wundef \
            -Wformat=2 -Wvla -Wdouble-promotion -Wno-unused-parameter
WARN := $(WARN_ALL) -Wstrict-prototypes -Wmissing-prototypes
WARN_CXX := $(WARN_ALL) -Wmissing-declarations -Wold-style-cast -Wnon-virtual-dtor
ifneq ($(WERROR),)
WARN += -Werror
WARN_CXX += -Werror
endif
ifneq ($(SANITIZE),)
SANFLAGS := -fsanitize=$(SANITIZE) -fno-omit-frame-pointer -fno-sanitize-recover=all
endif
DEPFLAGS = -MMD -MP
CPPFLAGS += -Isrc -Ianalysis -D_GNU_SOURCE $(PLPLOT_CFLAGS) $(EXR_CFLAGS) $(PNG_CFLAGS)
CFLAGS   += -std=c17 $(OPT) $(WARN) $(SANFLAGS) -pthread
CXXFLAGS += -std=c++17 $(OPT) $(WARN_CXX) $(SANFLAGS) -pthread $(CERES_CFLAGS)
LDFLAGS  += $(SANFLAGS) -pthread
LIBS     := $(EMBREE_LIBS) $(EXR_LIBS) $(ASSIMP_LIBS) $(PNG_LIBS) $(CJSON_LIBS) $(PLPLOT_LIBS) -lm

LIB_SRC := $(wildcard src/*.c src/core/*.c src/lens/*.c src/seq/*.c src/fit/*.c \
             src/nonseq/*.c src/io/*.c analysis/*.c)
LIB_CXX := $(wildcard src/fit/*.cc)
CLI_SRC := $(wildcard src/cli/*.c)
TEST_SRC := $(wildcard tests/unit/*.c)

LIB_O  := $(LIB_SRC:%.c=$(BUILD)/%.o) $(LIB_CXX:%.cc=$(BUILD)/%.o)
CLI_O  := $(CLI_SRC:%.c=$(BUILD)/%.o)
TEST_O := $(TEST_SRC:%.c=$(BUILD)/%.o)
ifneq ($(LIB_CXX),)
LIBS += $(CERES_LIBS)
LINK := $(CXX)
else
LINK := $(CC)
endif

LIBA    := $(BUILD)/libpetzval.a
SOMAJOR := $(firstword $(subst ., ,$(VERSION)))
SONAME  := libpetzval.so.$(SOMAJOR)
LIBSO   := $(BUILD)/libpetzval.so.$(VERSION)
LIBDIR  ?= $(PREFIX)/lib
PETZVAL := $(BUILD)/petzval
UNIT    := $(BUILD)/unit-tests

.PHONY: all test check check-docs check-cmds check-install bench fuzz corpus install demo clean deps

all: $(PETZVAL) $(LIBSO)

# The library's objects serve the static and the shared library: position
# independent, and only what src/petzval.h declares (PZ_API) is exported.
$(LIB_O): CPPFLAGS += -DPZ_BUILDING_LIBRARY
$(LIB_O): CFLAGS += -fPIC -fvisibility=hidden
$(LIB_O): CXXFLAGS += -fPIC -fvisibility=hidden
# (and rebuilt when these flags change: an older build tree has no -fPIC objects)
$(LIB_O): Makefile

$(BUILD)/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/%.o: %.cc
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) $(DEPFLAGS) -c $< -o $@

# Shipped files (catalogues, prescriptions) are found beside the binary, in the
# installed share, or last in this source tree, wherever BUILD puts the binary.
$(BUILD)/src/cli/common.o: CPPFLAGS += -DPZ_SOURCE_DIR='"$(CURDIR)"'

$(LIBA): $(LIB_O)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(LIBSO): $(LIB_O) src/petzval.map
	$(LINK) $(LDFLAGS) -shared -Wl,-soname,$(SONAME) -Wl,--version-script=src/petzval.map \
		$(if $(SANITIZE),,-Wl,--no-undefined) -o $@ $(LIB_O) $(LIBS)
	ln -sf $(notdir $@) $(BUILD)/$(SONAME)
	ln -sf $(SONAME) $(BUILD)/libpetzval.so

ifneq ($(strip $(MPI_LIBS)),)
$(BUILD)/src/cli/stray_mpi.o: CPPFLAGS += -DPZ_HAVE_MPI $(MPI_CFLAGS)
endif
$(BUILD)/src/cli/stray_mpi.o: Makefile

$(PETZVAL): $(CLI_O) $(LIBA)
	$(LINK) $(LDFLAGS) -o $@ $(CLI_O) $(LIBA) $(LIBS) $(MPI_LIBS)

$(UNIT): $(TEST_O) $(LIBA)
	$(LINK) $(LDFLAGS) -o $@ $(TEST_O) $(LIBA) $(LIBS) $(CRITERION_LIBS)

# Unit tests (Criterion prints the summary line CI reads), golden files, the
# CLI tests, the command checks, and the installed library.
test: $(PETZVAL) $(UNIT) $(BUILD)/golden-check
	$(UNIT) --jobs 2
	$(BUILD)/golden-check $(PETZVAL) tests/golden/*.golden
	PETZVAL=$(PETZVAL) sh tests/cli.sh
	PETZVAL=$(PETZVAL) sh tests/cli_extra.sh
	PETZVAL=$(PETZVAL) sh tests/cli_stray_report.sh
	PETZVAL=$(PETZVAL) sh tests/check_cmds.sh
	$(if $(SANITIZE),@echo "check-install: skipped in the sanitizer build",$(MAKE) --no-print-directory check-install)

# The same tests under AddressSanitizer and UndefinedBehaviorSanitizer.
# Criterion reports a test whose worker leaks as passed: the log is searched for
# any sanitizer report, which fails the check. (Criterion itself leaks a timeout
# entry when a test with .timeout runs beside another: the tests set none.)
check:
	@mkdir -p build/san
	@LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	$(MAKE) BUILD=build/san SANITIZE=address,undefined OPT='-O1 -g' test \
		> build/san/check.log 2>&1; st=$$?; cat build/san/check.log; \
	if grep -qE 'ERROR: (Leak|Address)Sanitizer|runtime error:' build/san/check.log; then \
		echo "check: a sanitizer reported an error (above)"; exit 1; fi; exit $$st

check-docs:
	mandoc -T lint -W warning man/*.1 man/*.5

# ---- set-up ----------------------------------------------------------------------
# python3: the CLI tests read JSON output with its json module.
DEB_PKGS := build-essential pkg-config libembree-dev libopenexr-dev libceres-dev \
            libcjson-dev libplplot-dev plplot-driver-cairo libassimp-dev libpng-dev libcriterion-dev \
            clang libclang-rt-14-dev afl++ mandoc openexr python3
# Open MPI for `mpirun petzval stray`; chromium for the headless check of the HTML report.
DEB_PKGS += libopenmpi-dev openmpi-bin chromium
deps:
	@missing=$$(for p in $(DEB_PKGS); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -z "$$missing" ]; then echo "deps: all Debian packages present"; exit 0; fi; \
	sudo=; [ "$$(id -u)" -eq 0 ] || sudo=sudo; \
	echo "deps: installing$$(echo $$missing | tr '\n' ' ')"; \
	$$sudo apt-get update && \
	DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y --no-install-recommends $$missing

# A real job on a shipped lens, from a fresh machine.
demo: deps
	$(MAKE) all
	$(PETZVAL) lens prescriptions/codev_double_gauss.zmx

# The program, its shipped files and manuals; the library (static and shared,
# versioned soname), its header and a pkg-config file.
$(BUILD)/petzval.pc: src/petzval.pc.in src/core/version.h
	@mkdir -p $(@D)
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' -e 's|@VERSION@|$(VERSION)|' \
	    -e 's|@LIBS_PRIVATE@|$(strip $(LIBS)) -lstdc++|' $< > $@

install: all $(BUILD)/petzval.pc
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/petzval/prescriptions/catalogs \
	        $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man5 \
	        $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(PREFIX)/include
	install -m 755 $(PETZVAL) $(DESTDIR)$(PREFIX)/bin/petzval
	install -m 644 prescriptions/*.zmx prescriptions/README.md $(DESTDIR)$(PREFIX)/share/petzval/prescriptions/
	install -m 644 prescriptions/catalogs/*.* $(DESTDIR)$(PREFIX)/share/petzval/prescriptions/catalogs/
	install -m 644 man/*.1 $(DESTDIR)$(PREFIX)/share/man/man1/
	install -m 644 man/*.5 $(DESTDIR)$(PREFIX)/share/man/man5/
	install -m 644 $(LIBA) $(DESTDIR)$(LIBDIR)/libpetzval.a
	install -m 755 $(LIBSO) $(DESTDIR)$(LIBDIR)/
	ln -sf $(notdir $(LIBSO)) $(DESTDIR)$(LIBDIR)/$(SONAME)
	ln -sf $(SONAME) $(DESTDIR)$(LIBDIR)/libpetzval.so
	install -m 644 src/petzval.h $(DESTDIR)$(PREFIX)/include/petzval.h
	install -m 644 $(BUILD)/petzval.pc $(DESTDIR)$(LIBDIR)/pkgconfig/petzval.pc

# Install into a temporary DESTDIR and build examples/lens_info.c against it,
# shared and static (tests/install.sh).
check-install: all $(BUILD)/petzval.pc
	@d=$$(mktemp -d) && $(MAKE) --no-print-directory install DESTDIR=$$d >/dev/null && \
	CC="$(CC)" sh tests/install.sh "$$d" "$(PREFIX)" "$(LIBDIR)"; st=$$?; rm -rf "$$d"; exit $$st

# Every subcommand has a man page, --help and a CLI test.
check-cmds: $(PETZVAL)
	PETZVAL=$(PETZVAL) sh tests/check_cmds.sh

# Golden files: petzval's reports against numbers from outside sources.
$(BUILD)/golden-check: tests/golden/golden_check.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) $< -o $@ $(CJSON_LIBS) -lm

# ---- long jobs (run in a session, not in CI) -----------------------------------------
# libFuzzer harnesses, one per parser; FUZZ_SECONDS each (the issue asks for 1800).
# Undefined behaviour is fatal (-fno-sanitize-recover=all): a report fails the run.
# Seeds: the shipped and test files, their truncations (every 1/16 of each file,
# as the reader's prefix tests cut them) and the corpus of $(CORPUS) when present.
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_FLAGS := -std=c17 -g -O1 -D_GNU_SOURCE -Isrc -fsanitize=fuzzer,address,undefined \
              -fno-sanitize-recover=all
FUZZ_LIB_SRC := $(wildcard src/core/*.c src/lens/*.c)
# A harness that needs more than src/core and src/lens names it here.
FUZZ_EXTRA_fuzz_scene := src/io/scene.c src/io/mesh.c $(CJSON_LIBS) $(ASSIMP_LIBS)
FUZZ_EXTRA_fuzz_ies := src/io/ies.c
FUZZERS := $(patsubst tests/fuzz/%.c,build/fuzz/%,$(wildcard tests/fuzz/fuzz_*.c))
build/fuzz/%: tests/fuzz/%.c $(FUZZ_LIB_SRC) $(wildcard src/io/*.c src/io/*.h)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $< $(FUZZ_LIB_SRC) $(FUZZ_EXTRA_$*) -lm -o $@
fuzz: $(FUZZERS)
	@rm -rf build/fuzz/trunc-zmx build/fuzz/trunc-agf; mkdir -p build/fuzz/trunc-zmx build/fuzz/trunc-agf; \
	for f in prescriptions/*.zmx tests/data/zmx/*.zmx prescriptions/catalogs/*.[aA][gG][fF]; do \
	  case $$f in *.zmx) d=build/fuzz/trunc-zmx;; *) d=build/fuzz/trunc-agf;; esac; \
	  n=$$(wc -c <"$$f"); s=$$((n / 16 + 1)); k=$$s; b=$$(basename "$$f"); \
	  while [ $$k -lt $$n ] && [ $$k -le 65536 ]; do head -c $$k "$$f" >"$$d/$$b-$$k"; k=$$((k + s)); done; \
	done; \
	for f in $(FUZZERS); do \
	  n=$$(basename $$f); mkdir -p build/fuzz/corpus-$$n; \
	  case $$n in \
	  *agf*) seeds="prescriptions/catalogs build/fuzz/trunc-agf $$( [ -d $(CORPUS)/agf ] && echo $(CORPUS)/agf )";; \
	  *scene*) seeds="examples/scenes tests/data/scene";; \
	  *ies*) seeds="tests/data/ies examples/lamps";; \
	  *) seeds="prescriptions tests/data/zmx tests/data/corpus_zmx build/fuzz/trunc-zmx $$( [ -d $(CORPUS)/zmx ] && echo $(CORPUS)/zmx ) $$( [ -d $(CORPUS)/opticsdb ] && echo $(CORPUS)/opticsdb )";; \
	  esac; \
	  echo "fuzz: $$n for $(FUZZ_SECONDS) s, seeds: $$seeds"; \
	  dict=; [ -f tests/fuzz/$$n.dict ] && dict=-dict=tests/fuzz/$$n.dict; \
	  $$f -max_total_time=$(FUZZ_SECONDS) -max_len=65536 -print_final_stats=1 $$dict \
	      -artifact_prefix=build/fuzz/ build/fuzz/corpus-$$n $$seeds || exit 1; \
	done

# Read every .zmx of ../shared/corpus (when present) and print the summary table.
CORPUS ?= ../shared/corpus
$(BUILD)/corpus-read: $(BUILD)/tests/corpus/corpus_read.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(LIBA) $(LIBS) -o $@
corpus: $(BUILD)/corpus-read
	@if [ -d $(CORPUS) ]; then $(BUILD)/corpus-read $(CORPUS); \
	else echo "corpus: $(CORPUS) not present; nothing to do"; fi

# Benchmarks: petzval bench (medians of 5 runs, each against a baseline of the
# same run), with the OpticsDatabase files of the corpus when present.
bench: $(PETZVAL) $(BUILD)/bench-embree $(BUILD)/bench-render $(BUILD)/bench-lightguide $(BUILD)/bench-fog $(BUILD)/bench-dense
	$(PETZVAL) bench $$( [ -d $(CORPUS)/opticsdb ] && echo --read $(CORPUS)/opticsdb )
	$(BUILD)/bench-embree
	PETZVAL=$(PETZVAL) sh tests/bench/bench_stray.sh
	$(BUILD)/bench-render examples/scenes/room-4m.json
	$(BUILD)/bench-lightguide examples/scenes/lightguide.json 20
	$(BUILD)/bench-render tests/bench/emitting-wall.json 96 64
	$(BUILD)/bench-fog
	$(BUILD)/bench-dense examples/scenes/lightguide-dense.json

# Speed against error of the render's ray path against plain Monte Carlo
# toward the whole rear surface (tests/bench/bench_render.c).
$(BUILD)/bench-render: $(BUILD)/tests/bench/bench_render.o $(BUILD)/tests/bench/bench_stats.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(BUILD)/tests/bench/bench_stats.o $(LIBA) $(LIBS) -o $@
-include $(BUILD)/tests/bench/bench_render.d $(BUILD)/tests/bench/bench_stats.d

# The cost of fog on the room against clear air in the same run (tests/bench/bench_fog.c).
$(BUILD)/bench-fog: $(BUILD)/tests/bench/bench_fog.o $(BUILD)/tests/bench/bench_stats.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(BUILD)/tests/bench/bench_stats.o $(LIBA) $(LIBS) -o $@
-include $(BUILD)/tests/bench/bench_fog.d

# The light guide's luminance map and uniformity, forward light tracing
# against the backward luminance meter at equal error (tests/bench/bench_lightguide.c).
$(BUILD)/bench-lightguide: $(BUILD)/tests/bench/bench_lightguide.o $(BUILD)/tests/bench/bench_stats.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(BUILD)/tests/bench/bench_stats.o $(LIBA) $(LIBS) -o $@
-include $(BUILD)/tests/bench/bench_lightguide.d

# The dense light guide: forward with and without diffusion jumps against
# backward path tracing at equal error (tests/bench/bench_dense.c).
$(BUILD)/bench-dense: $(BUILD)/tests/bench/bench_dense.o $(BUILD)/tests/bench/bench_stats.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(BUILD)/tests/bench/bench_stats.o $(LIBA) $(LIBS) -o $@
-include $(BUILD)/tests/bench/bench_dense.d

# Embree segment rates of the nonsequential scene against bare rtcIntersect1
# and the sequential trace (tests/bench/bench_embree.c).
$(BUILD)/bench-embree: $(BUILD)/tests/bench/bench_embree.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(LIBA) $(LIBS) -o $@

# The ghost table's speed (tests/bench/bench_ghosts.c): median of repeated runs.
$(BUILD)/bench-ghosts: $(BUILD)/tests/bench/bench_ghosts.o $(LIBA)
	$(LINK) $(LDFLAGS) $< $(LIBA) $(LIBS) -o $@

clean:
	rm -rf build

-include $(LIB_O:.o=.d) $(CLI_O:.o=.d) $(TEST_O:.o=.d)
