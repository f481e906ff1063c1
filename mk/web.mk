# web.mk — the web page's vendored libraries. `make vendor` installs the exact versions of
# package-lock.json and copies their dist files (and licences) into web/vendor/, which is
# committed so the page works offline with no build step.

VENDOR := web/vendor
NPM_UPLOT := node_modules/uplot
NPM_THREE := node_modules/three

.PHONY: vendor
vendor:
	npm ci --no-audit --no-fund
	rm -rf $(VENDOR)
	mkdir -p $(VENDOR)/uplot $(VENDOR)/three/examples/jsm/controls
	cp $(NPM_UPLOT)/dist/uPlot.esm.js $(NPM_UPLOT)/dist/uPlot.min.css $(NPM_UPLOT)/LICENSE \
	  $(VENDOR)/uplot/
	cp $(NPM_THREE)/build/three.module.js $(NPM_THREE)/build/three.core.js $(NPM_THREE)/LICENSE \
	  $(VENDOR)/three/
	cp $(NPM_THREE)/examples/jsm/controls/OrbitControls.js $(VENDOR)/three/examples/jsm/controls/
	node -e 'for (const p of ["uplot", "three"]) console.log(p, require("./node_modules/" + p + "/package.json").version)' \
	  > $(VENDOR)/VERSIONS
