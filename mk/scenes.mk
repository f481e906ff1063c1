# make bench-scenes: every reference scene and the example at each preset (wall time, steps, iterations
# per step, headline figures). Part of `make bench`.
.PHONY: bench-scenes
bench-scenes: $(BIN)
	/usr/bin/python3 bench/scenes.py $(BIN)
bench: bench-scenes
