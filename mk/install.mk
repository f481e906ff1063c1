# mk/install.mk — `make install PREFIX=/usr/local DESTDIR=`: the binary in $(BINDIR), the web
# page and the example cases in $(DATADIR)/{web,cases}, the man page in $(MANDIR). An
# installed `avanet serve` finds web/ and cases/ in ../share/avanet from its own directory,
# so BINDIR and DATADIR keep that relation; DESTDIR stages the tree (packaging) and the
# binary finds its data inside the staged tree too. `make uninstall` removes what install put.
PREFIX  ?= /usr/local
DESTDIR ?=
BINDIR  := $(PREFIX)/bin
DATADIR := $(PREFIX)/share/avanet
MANDIR  := $(PREFIX)/share/man/man1
INSTALL ?= install
# What is installed besides the binary: every file of web/, the example and reference
# designs and the material point's example.
INSTALL_WEB   := $(shell find web -type f ! -name '.*' 2>/dev/null)
INSTALL_CASES := cases/example.json $(wildcard cases/reference/*.json cases/material/*.json)

.PHONY: install uninstall
install: $(BIN)
	$(INSTALL) -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(MANDIR)
	$(INSTALL) -m 755 $(BIN) $(DESTDIR)$(BINDIR)/avanet
	$(INSTALL) -m 644 docs/avanet.1 $(DESTDIR)$(MANDIR)/avanet.1
	@for f in $(INSTALL_WEB) $(INSTALL_CASES); do \
	  $(INSTALL) -D -m 644 "$$f" "$(DESTDIR)$(DATADIR)/$$f" || exit 1; done
	@echo "install: $(DESTDIR)$(BINDIR)/avanet, $(DESTDIR)$(DATADIR)/{web,cases}," \
	  "$(DESTDIR)$(MANDIR)/avanet.1"

uninstall:
	rm -f $(DESTDIR)$(BINDIR)/avanet $(DESTDIR)$(MANDIR)/avanet.1
	rm -rf $(DESTDIR)$(DATADIR)
