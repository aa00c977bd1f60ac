#!/usr/bin/env bash
# Load benchmark of the prediction service (`spinaxis serve`): requests/s and p99 latency of
#   GET /api/v1/satellites/SCD1/predictions?mode=daily_update
# at 64 concurrent connections against a release build, on loopback only.
# Not part of the tests. Needs `wrk` (apt-get install wrk) or `oha` (cargo install oha).
#
#   scripts/loadtest.sh [duration_s=15] [connections=64]
#
# It builds the release binary, starts `spinaxis serve` on a temporary database and a
# free 127.0.0.1 port, creates an operator token, stores one daily_update run of SCD1,
# runs the load for the given duration (bounded), prints the figures, and stops the server.
set -euo pipefail
cd "$(dirname "$0")/.."

DURATION_S="${1:-15}"
CONNECTIONS="${2:-64}"
THREADS=2
TARGET_DIR="${CARGO_TARGET_DIR:-target}"

cargo build --release --bin spinaxis
WORK="$(mktemp -d)"
BIN="$WORK/spinaxis"
cp "$TARGET_DIR/release/spinaxis" "$BIN"   # a private copy: other builds may overwrite target/
DB="$WORK/load.db"
PORT="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()')"
BASE="http://127.0.0.1:$PORT"
URL="$BASE/api/v1/satellites/SCD1/predictions?mode=daily_update"

TOKEN="$("$BIN" token create --name loadtest --role operator --db "$DB")"
RUST_LOG=warn "$BIN" serve --db "$DB" --bind "127.0.0.1:$PORT" --static-dir "$WORK" >"$WORK/serve.log" 2>&1 &
SERVER_PID=$!
cleanup() {
    kill -TERM "$SERVER_PID" 2>/dev/null || true
    wait "$SERVER_PID" 2>/dev/null || true
    rm -rf "$WORK"
}
trap cleanup EXIT

for _ in $(seq 1 100); do
    curl -fsS "$BASE/health" >/dev/null 2>&1 && break
    sleep 0.1
done
curl -fsS -X POST -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
    -d '{"mode":"daily_update"}' "$BASE/api/v1/satellites/SCD1/predictions" >/dev/null
BYTES="$(curl -fsS "$URL" | wc -c)"
echo "== GET $URL ($BYTES bytes per response), $CONNECTIONS connections, ${DURATION_S}s, $(nproc) cores, load average before: $(cut -d" " -f1-3 /proc/loadavg)"

if command -v oha >/dev/null 2>&1; then
    oha --no-tui -z "${DURATION_S}s" -c "$CONNECTIONS" "$URL" | tee "$WORK/out.txt"
    RPS="$(grep -m1 'Requests/sec' "$WORK/out.txt" | awk '{print $2}')"
    P99="$(grep -m1 '99.00%' "$WORK/out.txt" | awk '{print $3, $4}')"
elif command -v wrk >/dev/null 2>&1; then
    wrk -t "$THREADS" -c "$CONNECTIONS" -d "${DURATION_S}s" --latency "$URL" | tee "$WORK/out.txt"
    RPS="$(awk '/Requests\/sec/ {print $2}' "$WORK/out.txt")"
    P99="$(awk '$1 == "99%" {print $2}' "$WORK/out.txt")"
else
    echo "neither wrk nor oha found: apt-get install wrk, or cargo install oha" >&2
    exit 1
fi
echo "== result: ${RPS} requests/s, p99 ${P99} (target: >= 5000 requests/s, p99 < 20 ms)"
