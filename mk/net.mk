# Net and equilibrium-solver benchmark: `make bench-net` (also run by `make bench`).
.PHONY: bench-net
bench: bench-net

$(BUILD)/bench/bench_net: bench/bench_net.c $(LIBCORE)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(PKG_CFLAGS) -o $@ $< $(LIBCORE) $(LDFLAGS) $(LDLIBS)

bench-net: $(BUILD)/bench/bench_net
	$(BUILD)/bench/bench_net
