# mk/accuracy.mk — the accuracy study: `make bench-accuracy` sweeps every knob on every
# reference scene and writes bench/accuracy.md, bench/accuracy.svg, bench/accuracy.json and
# web/accuracy.json (bench/accuracy.py; 5 to 12 minutes on this machine). Not part of `make
# test`; its logic is tested there by tests/integration/test_accuracy.py.
.PHONY: bench-accuracy
bench-accuracy: $(BIN)
	/usr/bin/python3 bench/accuracy.py $(BIN) --out bench --web web/accuracy.json
