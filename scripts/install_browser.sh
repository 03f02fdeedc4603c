#!/usr/bin/env bash
# Installs what the browser tests (tests/test_gui_*.py) need: Debian's chromium
# (+ driver) and Playwright for Python into the project venv. Idempotent: does
# nothing when both are there. Playwright's own browser download is never used
# (the tests launch /usr/bin/chromium), so `playwright install` is not run.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-$(pwd)/.venv}
if ! [ -x /usr/bin/chromium ]; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null
  else
    echo "install_browser: chromium missing and apt-get unavailable (not root?); browser tests will skip" >&2
    exit 0
  fi
fi
if [ -x "$VENV/bin/python" ] && ! "$VENV/bin/python" -c "import playwright" 2>/dev/null; then
  want=$(grep -o '"playwright==[^"]*"' pyproject.toml | tr -d '"' || true)
  "$VENV/bin/pip" install -q "${want:-playwright}"
fi
