#!/usr/bin/env bash
# Browser tests of the dashboard: starts the real `spinaxis serve` on a free 127.0.0.1 port
# with a temporary database, and drives Debian's Chromium headless through playwright-core
# (no browser download). Installs Debian's chromium with apt-get when /usr/bin/chromium is
# missing (as root, or through passwordless sudo); needs Node.js >= 20 and npm.
# Non-interactive: safe in CI (CI=true, no stdin). `tests/browser/run.sh test/FILE.test.js`
# runs only the files named (paths relative to tests/browser/).
#
# The binary is the one `cargo test` builds for the integration tests: `cargo build --bin`
# would build it again with other features of tokio, hyper, sqlx… (the tests' dev-dependency
# features), recompiling them. `cargo test --no-run` with scripts/test's target selection is
# a no-op after `cargo test` and names that binary. SPINAXIS_BIN overrides it.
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

if [ -z "${SPINAXIS_BIN:-}" ]; then
  echo "== the spinaxis binary of cargo test (cargo test --lib --bins --tests --no-run)"
  built="$(cargo test --lib --bins --tests --no-run --message-format=json-render-diagnostics </dev/null |
    node -e '
      let text = "";
      process.stdin.on("data", (d) => (text += d)).on("end", () => {
        for (const line of text.split("\n")) {
          if (!line.startsWith("{")) continue;
          const m = JSON.parse(line);
          if (m.reason === "compiler-artifact" && m.target.name === "spinaxis" &&
              m.target.kind.includes("bin") && !m.profile.test && m.executable) {
            console.log(m.executable);
          }
        }
      });')"
  if [ -z "$built" ] || [ ! -x "$built" ]; then
    echo "cargo test --no-run named no spinaxis binary" >&2
    exit 1
  fi
  # A private copy: with a CARGO_TARGET_DIR shared between checkouts, another build may
  # replace target/debug/spinaxis while the tests run.
  bin_dir="$(mktemp -d)"
  trap 'rm -rf "$bin_dir"' EXIT
  cp "$built" "$bin_dir/spinaxis"
  export SPINAXIS_BIN="$bin_dir/spinaxis"
fi
echo "== binary: $SPINAXIS_BIN"

echo "== browser tests (screenshots in $repo/target/screenshots)"
cd "$here"
# Arguments, when given, name the test files to run (e.g. test/band-alert.test.js);
# without, every file in test/.
if [ "$#" -gt 0 ]; then
  node --test --test-reporter=spec --test-timeout=180000 "$@" </dev/null
else
  node --test --test-reporter=spec --test-timeout=180000 test/ </dev/null
fi
