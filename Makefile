# shiftlab -- build, test and report.
#
# == CHANGE THE SETTINGS BELOW TO SUIT YOUR ENVIRONMENT ====================
CC       ?= cc
OPT      ?= -O2
CFLAGS   ?= $(OPT) -g
BUILD    ?= build
SANITIZE ?=
# Debian packages: scripts/packages.txt; `make deps` installs the missing
# ones (a no-op when none is). DEPS_SKIP=1 skips the check.
DEPS_SKIP ?=
# == END OF SETTINGS ========================================================

WARN    = -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wno-unused-parameter
# The core (src/) sees only its own libraries' headers: a Cairo, GL or
# render/ include there fails the build. render/ adds the drawing libraries.
#
# Start-up (src/lazy.h): the executable links the core's libraries only
# (SUNDIALS, inih and nettle statically; libc and libm), so commands that do not
# draw never map the drawing stack. render/ and the drawing commands (CLI_DRAW_SRC) go
# into the module $(RENDER_SO), dlopen'ed by those commands; a render file
# that needs a new library adds its pkg-config name to RENDER_PKGS (the module
# links it, the executable never does). LAPACKE is dlopen'ed by the modal
# analysis. Tests, benchmarks and fuzzers link the archives and every library.
CORE_PKGS   = inih nettle lapacke
RENDER_PKGS = cairo pangocairo pangoft2 fontconfig osmesa libwebp libwebpmux libwebpdemux libpng \
              libcrypto librsvg-2.0 libavcodec libavformat libavutil libswscale libavfilter
# libmatio (src/matfile.c) is dlopen'ed too, by the first MAT file written or
# read: the core sees its header; the tests link it for their own MAT files.
LAZY_CORE_PKGS = matio
CORE_PKG_CFLAGS := $(shell pkg-config --cflags $(CORE_PKGS) $(LAZY_CORE_PKGS) 2>/dev/null)
PKG_CFLAGS := $(shell pkg-config --cflags $(CORE_PKGS) $(LAZY_CORE_PKGS) $(RENDER_PKGS) 2>/dev/null)
PKG_LIBS   := $(shell pkg-config --libs $(RENDER_PKGS) $(CORE_PKGS) $(LAZY_CORE_PKGS) 2>/dev/null)
# OSMesa is not linked: render/glr.c loads it with the first GL context; nor
# is libav (AV_PKGS, ~130 libraries behind it): render/av_lazy.c loads it with
# the first call, so `plot` and `compare` never map it
AV_PKGS = libavcodec libavformat libavutil libswscale libavfilter
# nor librsvg (render/rsvg_lazy.c, loaded by the first SVG drawn into a PDF/PNG
# report); its GLib and GIO stay linked (pango needs GLib)
RENDER_LIBS := $(shell pkg-config --libs $(filter-out osmesa librsvg-2.0 $(AV_PKGS),$(RENDER_PKGS)) 2>/dev/null) \
               $(shell pkg-config --libs gio-2.0 2>/dev/null)
SUNDIALS_LIBS = -lsundials_cvodes -lsundials_nvecserial -lsundials_sunmatrixdense \
                -lsundials_sunlinsoldense
BASE_CFLAGS   = -std=c11 -D_GNU_SOURCE $(CFLAGS) $(SANITIZE) $(WARN) -MMD -MP
CORE_CFLAGS   = $(BASE_CFLAGS) -Isrc $(CORE_PKG_CFLAGS)
RENDER_CFLAGS = $(BASE_CFLAGS) -Isrc -Irender $(PKG_CFLAGS)
CLI_CFLAGS    = $(BASE_CFLAGS) -Isrc -Irender -Icli $(PKG_CFLAGS)
LIBS    = $(PKG_LIBS) $(SUNDIALS_LIBS) -llapacke -lpthread -ldl -lm
EXE_LIBS = -Wl,-Bstatic $(SUNDIALS_LIBS) -linih -lnettle -Wl,-Bdynamic -lpthread -ldl -lm
LDFLAGS ?=

# src/ -> libshiftlab-core.a, render/ -> libshiftlab-render.a (uses core),
# cli/ (less main.c) -> libshiftlab-cli.a (uses both); the binary and the
# tests link all three, in that order.
CORE_SRC   := $(sort $(wildcard src/*.c))
RENDER_SRC := $(sort $(wildcard render/*.c))
CLI_SRC    := $(filter-out cli/main.c,$(sort $(wildcard cli/*.c)))
# the commands that draw: in the render module with render/
CLI_DRAW_SRC := cli/cmd_report.c cli/cmd_views.c cli/cmd_compare.c cli/report_out.c
CLI_EXE_SRC  := $(filter-out $(CLI_DRAW_SRC),$(CLI_SRC))
TEST_SRC   := $(sort $(wildcard tests/test_*.c))
CORE_O     := $(CORE_SRC:%.c=$(BUILD)/%.o)
# objects of the module are position-independent, in their own folders so
# objects of an earlier non-PIC build are never reused
RENDER_O   := $(RENDER_SRC:render/%.c=$(BUILD)/render-pic/%.o)
CLI_DRAW_O := $(CLI_DRAW_SRC:cli/%.c=$(BUILD)/cli-pic/%.o)
CLI_EXE_O  := $(CLI_EXE_SRC:%.c=$(BUILD)/%.o)
CLI_O      := $(CLI_EXE_O) $(CLI_DRAW_O)
CORE_A     := $(BUILD)/libshiftlab-core.a
RENDER_A   := $(BUILD)/libshiftlab-render.a
CLI_A      := $(BUILD)/libshiftlab-cli.a
LIB_A      := $(CLI_A) $(RENDER_A) $(CORE_A)
TEST_BIN   := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
DEPFILES   := $(CORE_O:.o=.d) $(RENDER_O:.o=.d) $(CLI_O:.o=.d) $(BUILD)/cli/main.d \
              $(TEST_BIN:=.d)

BIN = shiftlab
ifneq ($(BUILD),build)
BIN = $(BUILD)/shiftlab
endif
RENDER_SO = $(BIN)-render.so

.PHONY: all deps layers test check report bench golden fuzz clean
.DEFAULT_GOAL := all

all: deps
	@$(MAKE) --no-print-directory $(BIN) $(RENDER_SO)

deps:
	@[ -n "$(DEPS_SKIP)" ] || sh scripts/deps.sh build

$(BUILD)/src/%.o: src/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CORE_CFLAGS) -c $< -o $@

$(BUILD)/render-pic/%.o: render/%.c
	@mkdir -p $(dir $@)
	$(CC) $(RENDER_CFLAGS) -fPIC -c $< -o $@

$(BUILD)/cli-pic/%.o: cli/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -fPIC -c $< -o $@

$(BUILD)/cli/%.o: cli/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -c $< -o $@

$(CORE_A): $(CORE_O)
	@rm -f $@
	ar rcs $@ $^

$(RENDER_A): $(RENDER_O)
	@rm -f $@
	ar rcs $@ $^

$(CLI_A): $(CLI_O)
	@rm -f $@
	ar rcs $@ $^

$(RENDER_SO): $(CLI_DRAW_O) $(RENDER_O)
	$(CC) -shared $(CFLAGS) $(SANITIZE) $(LDFLAGS) -o $@ $^ $(RENDER_LIBS) -lm

# -rdynamic and the whole core archive: the module's core symbols resolve here
$(BIN): $(BUILD)/cli/main.o $(CLI_EXE_O) $(CORE_A) | $(RENDER_SO)
	$(CC) $(CFLAGS) $(SANITIZE) $(LDFLAGS) -rdynamic -o $@ $(BUILD)/cli/main.o $(CLI_EXE_O) \
	    -Wl,--whole-archive $(CORE_A) -Wl,--no-whole-archive $(EXE_LIBS)

$(BUILD)/tests/%: tests/%.c $(LIB_A)
	@mkdir -p $(dir $@)
	$(CC) $(CLI_CFLAGS) -Itests -o $@ $< $(LIB_A) $(LIBS) -lcmocka

# The dependency rule (ARCHITECTURE.md): the core names no drawing library.
layers:
	@if grep -rln 'render/\|cairo\|GL/\|pango\|webp' src/; then \
	  echo "layers: the files above in src/ name render/ or a drawing library" >&2; exit 1; fi
	@if grep -rlE '^(<<<<<<<|>>>>>>>) ' --exclude-dir=out --exclude-dir='build*' --exclude-dir=.git \
	    --exclude='*.png' --exclude='*.mat' --exclude='*.gz' . ; then \
	  echo "layers: the files above hold merge-conflict markers" >&2; exit 1; fi

test: deps layers
	@[ -n "$(DEPS_SKIP)" ] || sh scripts/deps.sh test optional
	@$(MAKE) --no-print-directory $(BIN) $(RENDER_SO) $(TEST_BIN)
	@BIN=$(BIN) BUILD=$(BUILD) sh scripts/run-tests.sh $(TEST_BIN)

check:
	@LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	$(MAKE) --no-print-directory test BUILD=build-asan OPT=-O1 \
	    SANITIZE="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all"

report: all
	./$(BIN) report scenarios/paper.ini -o out/paper
	@echo "report: out/paper/index.html, out/paper/report.png"

$(BUILD)/bench_core: bench/bench_core.c $(CORE_A)
	$(CC) $(CORE_CFLAGS) -o $@ $< $(CORE_A) $(LIBS)

$(BUILD)/bench_anim: bench/bench_anim.c $(RENDER_A) $(CORE_A)
	$(CC) $(RENDER_CFLAGS) -o $@ $< $(RENDER_A) $(CORE_A) $(LIBS)

$(BUILD)/bench_video: bench/bench_video.c $(RENDER_A) $(CORE_A)
	$(CC) $(RENDER_CFLAGS) -o $@ $< $(RENDER_A) $(CORE_A) $(LIBS)

$(BUILD)/anim_quality: bench/anim_quality.c $(RENDER_A) $(CORE_A)
	$(CC) $(RENDER_CFLAGS) -o $@ $< $(RENDER_A) $(CORE_A) $(LIBS)

bench: all $(BUILD)/bench_core $(BUILD)/bench_anim $(BUILD)/bench_video $(BUILD)/anim_quality
	@sh bench/run.sh

# libFuzzer targets (clang): make fuzz FUZZ_SECONDS=600 [FUZZ_TARGETS="scenario csv"]
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?= scenario netlist csv tmpl json
FUZZ_CC ?= clang
FUZZ_FLAGS = -g -O1 -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
fuzz: deps
	@command -v $(FUZZ_CC) >/dev/null || { echo "fuzz: needs clang (apt-get install clang)"; exit 1; }
	@mkdir -p build-fuzz
	@for t in $(FUZZ_TARGETS); do \
	  $(FUZZ_CC) -std=c11 -D_GNU_SOURCE $(FUZZ_FLAGS) -Isrc -Irender -Itests $(PKG_CFLAGS) \
	    -DFUZZ_TARGET=fuzz_$$t tests/fuzz/libfuzzer_main.c tests/fuzz/targets.c \
	    $(CORE_SRC) $(RENDER_SRC) -o build-fuzz/fuzz_$$t $(LIBS) || exit 1; \
	  mkdir -p build-fuzz/corpus_$$t; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  build-fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -max_len=65536 -timeout=10 \
	    -artifact_prefix=build-fuzz/crash_$$t- build-fuzz/corpus_$$t tests/fuzz/corpus/$$t \
	    2>&1 | tail -3 || exit 1; \
	done

golden: all
	sh scripts/golden.sh

clean:
	rm -rf build build-asan build-fuzz $(BIN) $(RENDER_SO)

-include $(DEPFILES)
