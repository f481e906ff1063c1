# mk/cluster.mk — `make bench-cluster`: jobs per second through one and two daemons sharing
# one PostgreSQL database, one on SQLite, and the claim latency (bench/cluster.py; about a
# minute). Not part of `make test`; the cluster's behaviour is tested by
# tests/integration/test_cluster.py.
.PHONY: bench-cluster
bench-cluster: $(BIN)
	/usr/bin/python3 bench/cluster.py $(BIN)

bench: bench-cluster
