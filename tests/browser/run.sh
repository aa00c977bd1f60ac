#!/usr/bin/env bash
# Browser tests of the dashboard (issue 6): builds `spinaxis`, starts the real server on a
# free 127.0.0.1 port with a temporary database, and drives Debian's Chromium headless
# through playwright-core (no browser download). Installs Debian's chromium with apt-get
# when /usr/bin/chromium is missing (as root, or through passwordless sudo); needs
# Node.js >= 20 and npm. Non-interactive: safe in CI (CI=true, no stdin).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
cd "$repo"

if [ ! -x /usr/bin/chromium ]; then
  echo "== installing Debian chromium (apt-get)"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo -n"; fi
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -q </dev/null
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium </dev/null
fi

if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "browser tests need Node.js >= 20 and npm (not found)" >&2
  exit 1
fi

echo "== npm ci (tests/browser)"
(cd "$here" && npm ci --no-audit --no-fund --loglevel=error </dev/null)

echo "== cargo build --bin spinaxis"
cargo build --bin spinaxis
target_dir="${CARGO_TARGET_DIR:-$repo/target}"
if [ -z "${SPINAXIS_BIN:-}" ]; then
  # A private copy: with a CARGO_TARGET_DIR shared between checkouts, another build may
  # replace target/debug/spinaxis while the tests run.
  bin_dir="$(mktemp -d)"
  trap 'rm -rf "$bin_dir"' EXIT
  cp "$target_dir/debug/spinaxis" "$bin_dir/spinaxis"
  export SPINAXIS_BIN="$bin_dir/spinaxis"
fi

echo "== browser tests (screenshots in $repo/target/screenshots)"
cd "$here"
node --test --test-reporter=spec --test-timeout=180000 test/ </dev/null
