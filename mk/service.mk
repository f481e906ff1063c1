# The design service: the built-in OpenAPI document and the HTTP benchmark.

$(BUILD)/src/app/openapi.o: docs/openapi.json

.PHONY: bench-http
# Latency of a cached result and of health under wrk, 32 connections (see bench/http.sh).
bench-http:
	@AVANET_EXTRA_DEPS=wrk sh scripts/deps.sh
	@$(MAKE) --no-print-directory all
	@sh bench/http.sh $(BIN)
