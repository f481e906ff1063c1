# mk/law.mk — the snow law's benchmark: `make bench-law` prints material-point updates
# per second (bench/bench_law.c).
BENCH_LAW := $(BUILD)/bench/bench_law

$(BENCH_LAW): bench/bench_law.c $(LIBCORE)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(PKG_CFLAGS) -o $@ $< $(LIBCORE) $(LDFLAGS) $(LDLIBS)

.PHONY: bench-law
bench-law: $(BENCH_LAW)
	$(BENCH_LAW)

bench: bench-law
