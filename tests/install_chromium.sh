#!/usr/bin/env bash
# Installs headless Chromium and its WebDriver (Debian packages chromium, chromium-driver) for
# tests/test_browser.py, when they are missing. Outside CI it never fails: where they cannot be
# installed (no root, no apt-get, no package mirror) it says so, and the browser test is skipped
# with that reason in pytest's summary. On CI (DRAKE_MON_CI set, as .ci/run does) it exits 1
# instead: a missing tool must fail the run, not skip its test.
set -u
give_up() {
    echo "install_chromium: $1"
    if [ -n "${DRAKE_MON_CI:-}" ] && [ "${DRAKE_MON_CI}" != 0 ]; then
        echo "install_chromium: DRAKE_MON_CI is set: failing" >&2
        exit 1
    fi
    exit 0
}
if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then
    echo "install_chromium: chromium and chromedriver already installed"
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    give_up "no apt-get here; the browser test will be skipped"
fi
SUDO=""
if [ "$(id -u)" != "0" ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else
        give_up "not root and no sudo; the browser test will be skipped"
    fi
fi
export DEBIAN_FRONTEND=noninteractive
if $SUDO apt-get update -q >/dev/null && \
   $SUDO apt-get install -y -q chromium chromium-driver >/dev/null; then
    echo "install_chromium: installed $(chromium --version 2>/dev/null)"
else
    give_up "apt-get could not install chromium chromium-driver; the browser test will be skipped"
fi
if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
    give_up "chromium or chromedriver still missing after apt-get; the browser test will be skipped"
fi
exit 0
