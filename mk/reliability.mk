# mk/reliability.mk — sanitizers, fuzzing and load (tests/fuzz, tests/load, scripts/).
#
#   make test-reliability       test-sanitize, then each fuzz target: in CI (`make test`)
#                               a fixed count, FUZZ_RUNS_CI=400000 executions from seed 1
#                               per target, so CI repeats exactly what passed here
#                               (measured 31-40 s for design, 17-22 s for http on the 2-core
#                               machine); run alone, 60 s per target by time
#   make test-sanitize          unit + integration suites under ASan+UBSan, the daemon's
#                               integration tests under TSan, `avanet run` on two reference
#                               cases under valgrind
#   make fuzz FUZZ_SECONDS=N    each libFuzzer target for N s (default 60) on its corpus
#   make fuzz-regress           each target once over its corpus (regress-* inputs included)
#   make load                   200 connections for 60 s against a fresh daemon
#                               (tests/load/; fails on a 5xx, an unanswered request, a
#                               job not done after the drain, RSS growth past 16 MB;
#                               not part of make test)
#
# Each sanitizer has its own build tree, so the objects of one never mix with another's.

ASAN_BUILD := build/asan
TSAN_BUILD := build/tsan
FUZZ_BUILD := build/fuzz
ASAN_SAN   := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
TSAN_SAN   := -fsanitize=thread
FUZZ_SECONDS ?= 60
FUZZ_TARGETS := design http

.PHONY: test-reliability test-sanitize sanitize-deps sanitize-asan sanitize-tsan \
        sanitize-valgrind fuzz fuzz-deps fuzz-build fuzz-regress load

# Part of `make test`, which sets FUZZ_RUNS=$(FUZZ_RUNS_CI): sanitizers, then each fuzzer
# for FUZZ_RUNS seeded executions (scripts/fuzz.sh), or for 60 s when FUZZ_RUNS is unset.
test-reliability:
	@$(MAKE) --no-print-directory test-sanitize
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=60

test-sanitize: sanitize-asan sanitize-tsan sanitize-valgrind

# Tools only these targets need (scripts/deps.sh installs what is missing).
sanitize-deps:
	@AVANET_EXTRA_DEPS=valgrind sh scripts/deps.sh
fuzz-deps:
	@AVANET_EXTRA_DEPS="clang libclang-rt-14-dev" sh scripts/deps.sh

sanitize-asan: sanitize-deps
	@$(MAKE) --no-print-directory -j2 BUILD=$(ASAN_BUILD) SAN="$(ASAN_SAN)" \
	  $(ASAN_BUILD)/avanet $(UNIT_SRC:tests/unit/%.c=$(ASAN_BUILD)/tests/%)
	@sh scripts/sanitize.sh asan $(ASAN_BUILD)

sanitize-tsan: sanitize-deps
	@$(MAKE) --no-print-directory -j2 BUILD=$(TSAN_BUILD) SAN="$(TSAN_SAN)" $(TSAN_BUILD)/avanet
	@sh scripts/sanitize.sh tsan $(TSAN_BUILD)

# valgrind needs a build without sanitizers: the normal one.
sanitize-valgrind: sanitize-deps $(BIN)
	@sh scripts/sanitize.sh valgrind $(BUILD)

# libFuzzer: clang, the project's code with -fsanitize=fuzzer-no-link so the fuzzer sees
# its coverage; the system libraries (cJSON, SQLite, MHD) are not instrumented.
FUZZ_CFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -Iinclude -Isrc/app -g -O1 \
  -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all \
  $(PKG_CFLAGS)
FUZZ_SRC := $(CORE_SRC) $(IO_SRC) $(filter-out src/app/main.c,$(APP_SRC))
FUZZ_OBJ := $(FUZZ_SRC:%.c=$(FUZZ_BUILD)/%.o)
FUZZ_BIN := $(FUZZ_TARGETS:%=$(FUZZ_BUILD)/fuzz_%)

$(FUZZ_BUILD)/src/%.o: src/%.c
	@mkdir -p $(dir $@)
	clang $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link -MMD -MP -c $< -o $@

$(FUZZ_BUILD)/src/app/openapi.o: docs/openapi.json

$(FUZZ_BUILD)/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_OBJ)
	clang $(FUZZ_CFLAGS) -fsanitize=fuzzer -o $@ $^ $(PKG_LIBS) -lpthread -lm

# Named here so make keeps them (objects reached only through a pattern rule are deleted).
.SECONDARY: $(FUZZ_OBJ)

fuzz-build: $(FUZZ_BIN)

fuzz: fuzz-deps
	@$(MAKE) --no-print-directory -j2 fuzz-build
	@sh scripts/fuzz.sh $(FUZZ_BUILD) $(FUZZ_SECONDS) $(FUZZ_TARGETS)

fuzz-regress: fuzz-deps
	@$(MAKE) --no-print-directory -j2 fuzz-build
	@sh scripts/fuzz.sh $(FUZZ_BUILD) 0 $(FUZZ_TARGETS)

load: $(BIN)
	@sh tests/load/run.sh $(BIN)

-include $(FUZZ_OBJ:.o=.d)
