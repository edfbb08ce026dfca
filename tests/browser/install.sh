#!/usr/bin/env bash
# Installs Debian's headless Chromium (package `chromium`, /usr/bin/chromium) for the
# browser test (tests/it/browser.rs), when it is missing and can be installed: as root or
# with passwordless sudo, with apt-get reachable. Otherwise it prints why in one line and
# exits 0 (CI must pass on a machine without network; the test then prints the reason and
# skips). Set BNLAB_REQUIRE_BROWSER=1 to make that case fail instead.
#
# Called by .ci/run before `cargo test --release`, and by the test itself when
# /usr/bin/chromium is missing.
set -uo pipefail
CHROMIUM=/usr/bin/chromium
unavailable() {
    echo "browser: SKIPPED, chromium not available: $1"
    if [ "${BNLAB_REQUIRE_BROWSER:-0}" = 1 ]; then exit 1; fi
    exit 0
}
if [ -x "$CHROMIUM" ]; then
    echo "browser: $($CHROMIUM --version 2>/dev/null || echo chromium) at $CHROMIUM"
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    unavailable "$CHROMIUM is missing and there is no apt-get to install it"
fi
if [ "$(id -u)" = 0 ]; then
    SUDO=()
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    SUDO=(sudo -n)
else
    unavailable "$CHROMIUM is missing, and this is neither root nor allowed passwordless sudo"
fi
LOG=$(mktemp /tmp/bnlab-browser-apt.XXXXXX.log)
export DEBIAN_FRONTEND=noninteractive
if ! timeout 300 "${SUDO[@]}" apt-get update -qq >"$LOG" 2>&1 ||
    ! timeout 900 "${SUDO[@]}" apt-get install -y -qq --no-install-recommends chromium >>"$LOG" 2>&1; then
    unavailable "apt-get install chromium failed (see $LOG; no network?)"
fi
[ -x "$CHROMIUM" ] || unavailable "apt-get installed chromium, but $CHROMIUM is still missing (see $LOG)"
echo "browser: installed $($CHROMIUM --version 2>/dev/null || echo chromium) at $CHROMIUM"
