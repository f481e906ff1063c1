#!/bin/sh
# Browser tests of the web page: Debian's Chromium driven by playwright-core (node --test)
# against the real daemon, which each test file starts itself.
# Usage: sh tests/browser/run.sh BUILD_DIR. Installs what is missing: the chromium and
# fonts-dejavu-core packages (as root) and the npm packages pinned in package-lock.json.
set -u
BUILD=${1:-build}
cd "$(dirname "$0")/../.." || exit 3

missing=""
for p in chromium fonts-dejavu-core; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    if [ "$(id -u)" != 0 ]; then
        echo "browser: missing packages:$missing (run as root, or install them)" >&2
        exit 3
    fi
    echo "browser: installing$missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y -qq --no-install-recommends $missing >/dev/null || exit 3
fi

# npm ci only when the installed playwright-core is not the locked one.
want=$(node -e 'console.log(require("./package-lock.json").packages["node_modules/playwright-core"].version)')
have=$(node -e 'try { console.log(require("./node_modules/playwright-core/package.json").version) } catch { console.log("none") }')
if [ "$want" != "$have" ]; then
    echo "browser: npm ci (playwright-core $want)"
    npm ci --no-audit --no-fund >/dev/null || exit 3
fi

mkdir -p tests/artifacts
AVANET_BIN="$PWD/$BUILD/avanet" AVANET_WEB="$PWD/web" \
    exec node --test --test-reporter=tap --test-concurrency=1 tests/browser/*.test.mjs
