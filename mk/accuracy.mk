# mk/accuracy.mk — the accuracy study: `make bench-accuracy` sweeps every knob on every
# reference scene and writes bench/accuracy.md, bench/accuracy.svg, bench/accuracy.json,
# web/accuracy.json and src/io/preset_errors.h, the presets' measured errors that
# src/io/design.c compiles in (bench/accuracy.py; 20 to 40 minutes on this machine). Not part
# of `make test`; its logic is tested there by tests/integration/test_accuracy.py.
.PHONY: bench-accuracy
bench-accuracy: $(BIN)
	/usr/bin/python3 bench/accuracy.py $(BIN) --out bench --web web/accuracy.json

# `make bench-bias`: what the net forces' remaining error is made of (the grid's alignment
# under the net, or a bias), and the finest cell condition (47) allows (bench/bias.py, about
# two minutes), into bench/bias.md; docs/accuracy.md reads it.
.PHONY: bench-bias
bench-bias: $(BIN)
	/usr/bin/python3 bench/bias.py $(BIN) > bench/bias.md.tmp && mv bench/bias.md.tmp bench/bias.md

bench: bench-bias
