# mk/estimate.mk — `make bench-estimate`: the error estimate of each run
# (numerics.error_estimate) against the true error on the reference scenes with a net or
# poles, the example and the deep periodic row of bench/scenes/ (bench/estimate.py), into
# bench/estimate.md. Runs the converged references (a quarter of standard's cell): about ten
# minutes, not part of `make test`;
# tests/unit/test_estimate.c holds the cheap check.
.PHONY: bench-estimate
bench-estimate: $(BIN)
	/usr/bin/python3 bench/estimate.py $(BIN) > bench/estimate.md
