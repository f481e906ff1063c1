# avanet — build, test and run. `make run` and `make test` install what is missing
# (Debian packages, as root) before they build; see scripts/deps.sh.

PKGS    := libmicrohttpd libcjson sqlite3 gsl libcrypto
PKGS    += zlib
PKGS    += libpq
BUILD   ?= build
CC      ?= gcc
OPT     ?= -O2
SAN     ?=
# CFLAGS and CPPFLAGS are the caller's (`make CFLAGS="-O2 -g"`); what the build needs is
# added to them, also when they are given on the command line.
CFLAGS  ?= $(OPT) -g
override CFLAGS   += -std=c11 -Wall -Wextra -Werror $(SAN)
override CPPFLAGS += -D_POSIX_C_SOURCE=200809L -Iinclude
# CHOLMOD (SuiteSparse) has no pkg-config file. GSL's CBLAS calls resolve to OpenBLAS:
# it stands on the link line in place of libgslcblas (STACK.md), and CHOLMOD uses it too.
SPARSE_CFLAGS := -I/usr/include/suitesparse
SPARSE_LIBS   := -lcholmod -lsuitesparseconfig
PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS) openblas 2>/dev/null) $(SPARSE_CFLAGS)
PKG_LIBS   := $(filter-out -lgslcblas,$(shell pkg-config --libs $(PKGS) 2>/dev/null)) \
              $(SPARSE_LIBS) $(shell pkg-config --libs openblas 2>/dev/null)
LDLIBS  += $(PKG_LIBS) -lpthread -lm
LDFLAGS += $(SAN)

# Layers: the physics library (no I/O), JSON in and out above it, the programs on top.
CORE_SRC := $(wildcard src/core/*.c)
IO_SRC   := $(wildcard src/io/*.c)
APP_SRC  := $(wildcard src/app/*.c)
CORE_OBJ := $(CORE_SRC:%.c=$(BUILD)/%.o)
IO_OBJ   := $(IO_SRC:%.c=$(BUILD)/%.o)
APP_OBJ  := $(APP_SRC:%.c=$(BUILD)/%.o)
LIBCORE  := $(BUILD)/libavanet_core.a
LIBIO    := $(BUILD)/libavanet_io.a
LIBAPP   := $(BUILD)/libavanet_app.a
BIN      := $(BUILD)/avanet

UNIT_SRC := $(wildcard tests/unit/test_*.c)
UNIT_BIN := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)

.PHONY: all deps build test check unit integration run format format-check bench clean
.DEFAULT_GOAL := all

all: $(BIN)

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(PKG_CFLAGS) -MMD -MP -c $< -o $@

$(LIBCORE): $(CORE_OBJ)
	@mkdir -p $(dir $@)
	$(AR) rcs $@ $^
$(LIBIO): $(IO_OBJ)
	@mkdir -p $(dir $@)
	$(AR) rcs $@ $^
# main.c is not in the app library, so tests can link the commands and the server.
$(LIBAPP): $(filter-out $(BUILD)/src/app/main.o,$(APP_OBJ))
	@mkdir -p $(dir $@)
	$(AR) rcs $@ $^

$(BIN): $(BUILD)/src/app/main.o $(LIBAPP) $(LIBIO) $(LIBCORE)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD)/tests/%: tests/unit/%.c $(LIBAPP) $(LIBIO) $(LIBCORE)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(PKG_CFLAGS) -Itests/unit -o $@ $< $(LIBAPP) $(LIBIO) $(LIBCORE) \
	  $(LDFLAGS) $(LDLIBS) -lcmocka

deps:
	@sh scripts/deps.sh

build: deps
	@$(MAKE) --no-print-directory all

# The README's test command: installs, builds, runs every test — the suites, then the
# same suites under ASan+UBSan and ThreadSanitizer, the CLI under valgrind, and each fuzz
# target for a fixed, seeded number of executions (mk/reliability.mk, scripts/fuzz.sh).
FUZZ_RUNS_CI ?= 400000
# The plain suites run last, so the run ends on their summary line.
test: deps
	@$(MAKE) --no-print-directory test-reliability FUZZ_RUNS=$(FUZZ_RUNS_CI)
	@$(MAKE) --no-print-directory check

check: $(BIN) $(UNIT_BIN) format-check
	@sh tests/run.sh $(BUILD)

unit: $(UNIT_BIN)
	@sh tests/run.sh $(BUILD) unit

run: deps
	@$(MAKE) --no-print-directory all
	$(BIN) serve --listen 127.0.0.1 --port 8080 --db avanet.db --web web

format:
	clang-format -i $(wildcard src/*/*.c src/*/*.h include/avanet/*.h tests/unit/*.c tests/unit/*.h tests/fuzz/*.c bench/*.c)

format-check:
	@clang-format --dry-run -Werror $(wildcard src/*/*.c src/*/*.h include/avanet/*.h tests/unit/*.c tests/unit/*.h tests/fuzz/*.c bench/*.c)
	@echo "format: clean"

clean:
	rm -rf $(BUILD)

# Each area adds its own targets (benchmarks, sanitizers, web assets) in mk/.
-include $(wildcard mk/*.mk)
-include $(CORE_OBJ:.o=.d) $(IO_OBJ:.o=.d) $(APP_OBJ:.o=.d)
