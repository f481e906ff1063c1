# mk/accuracy.mk — the accuracy study: `make bench-accuracy` sweeps every knob on every
# reference scene and writes bench/accuracy.md, bench/accuracy.svg, bench/accuracy.json,
# web/accuracy.json and src/io/preset_errors.h, the presets' measured errors that
# src/io/design.c compiles in (bench/accuracy.py; 20 to 40 minutes on this machine). Not part
# of `make test`; its logic is tested there by tests/integration/test_accuracy.py.
.PHONY: bench-accuracy
bench-accuracy: $(BIN)
	/usr/bin/python3 bench/accuracy.py $(BIN) --out bench --web web/accuracy.json
