# mk/cost.mk — the cost model's fit: `make bench-cost` runs every reference scene, hard
# case, the example at each preset and periodic rows of 2-32 spans, and fits the seconds
# per unit of each term of av_design_cost_s (bench/cost.py; figures in bench/solver.md);
# `make bench-cost-price` measures them again and prices them with design.h's coefficients.
# `make bench-rows`: time per iteration against the row's length, and the linear pole
# scene against SciPy's sparse LU (bench/rows.py).
COST_TERMS := $(BUILD)/bench/cost_terms

$(COST_TERMS): bench/cost_terms.c $(LIBIO) $(LIBCORE)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(PKG_CFLAGS) -o $@ $< $(LIBIO) $(LIBCORE) $(LDFLAGS) $(LDLIBS)

.PHONY: bench-cost bench-cost-price bench-rows
# SciPy and NumPy come with scripts/deps.sh (the tests' references use them too).
bench-cost: $(BIN) $(COST_TERMS) deps
	OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/cost.py $(BIN) $(COST_TERMS)

bench-cost-price: $(BIN) $(COST_TERMS) deps
	OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/cost.py $(BIN) $(COST_TERMS) --price

bench-rows: $(BIN) deps
	OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/rows.py $(BIN)
	OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/rows.py $(BIN) --five
	OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/rows.py $(BIN) --scipy

bench: bench-rows bench-cost bench-cost-price
