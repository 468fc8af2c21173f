#!/usr/bin/env bash
# Installs headless Chromium and its WebDriver (Debian packages chromium, chromium-driver) for
# tests/test_browser.py, when they are missing. Never fails: where they cannot be installed
# (no root, no apt-get, no package mirror) it says so, and the browser test is skipped with
# that reason in pytest's summary.
set -u
if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then
    echo "install_chromium: chromium and chromedriver already installed"
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    echo "install_chromium: no apt-get here; the browser test will be skipped"
    exit 0
fi
SUDO=""
if [ "$(id -u)" != "0" ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else
        echo "install_chromium: not root and no sudo; the browser test will be skipped"
        exit 0
    fi
fi
export DEBIAN_FRONTEND=noninteractive
if $SUDO apt-get update -q >/dev/null && \
   $SUDO apt-get install -y -q chromium chromium-driver >/dev/null; then
    echo "install_chromium: installed $(chromium --version 2>/dev/null)"
else
    echo "install_chromium: apt-get could not install chromium chromium-driver;" \
         "the browser test will be skipped"
fi
exit 0
