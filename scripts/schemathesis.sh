#!/usr/bin/env bash
# A bounded schemathesis run against a throwaway `spinaxis serve`: 127.0.0.1, a new
# database in a temporary folder, an admin token, every check (`--checks all`), a fixed
# seed and a bounded number of examples per operation. It fails when the server and its
# OpenAPI document disagree (a 5xx, an undocumented status, a schema-invalid request
# accepted, a schema-valid one refused, …).
#
#   scripts/schemathesis.sh                      # the bounded run of scripts/test
#   SCHEMATHESIS_MAX_EXAMPLES=500 SCHEMATHESIS_SEED=7 scripts/schemathesis.sh   # longer
#
# Installs schemathesis from PyPI when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

MAX_EXAMPLES="${SCHEMATHESIS_MAX_EXAMPLES:-15}"
SEED="${SCHEMATHESIS_SEED:-20260913}"
VERSION=4.32.5

if ! command -v schemathesis >/dev/null 2>&1; then
    python3 -m pip install --quiet "schemathesis==$VERSION"
fi

cargo build --quiet --bin spinaxis
BIN="${CARGO_TARGET_DIR:-target}/debug/spinaxis"

WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() {
    if [ -n "$SERVER_PID" ]; then
        kill "$SERVER_PID" 2>/dev/null || true
        wait "$SERVER_PID" 2>/dev/null || true
    fi
    rm -rf "$WORK"
}
trap cleanup EXIT

DB="$WORK/spinaxis.db"
TOKEN="$("$BIN" token create --name schemathesis --role admin --db "$DB")"
PORT="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()')"
# Short limits keep every generated request cheap: a fast nightly model, short
# simulations, a short request time limit.
"$BIN" serve --db "$DB" --bind "127.0.0.1:$PORT" --no-scheduler \
    --products-dir "$WORK/products" --nightly-model persistence \
    --max-simulation-s 600 --request-timeout-s 20 >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
BASE="http://127.0.0.1:$PORT"
for _ in $(seq 1 100); do
    curl -fs "$BASE/health" >/dev/null 2>&1 && break
    sleep 0.2
done
curl -fs "$BASE/health" >/dev/null

status=0
schemathesis --config-file scripts/schemathesis.toml run "$BASE/api/v1/openapi.json" --url "$BASE" \
    --checks all --seed "$SEED" --max-examples "$MAX_EXAMPLES" --workers 2 \
    --phases examples,coverage,fuzzing --no-shrink \
    --header "Authorization: Bearer $TOKEN" \
    --request-timeout 30 --suppress-health-check all \
    --report junit --report-dir "$WORK/report" || status=$?
if [ "$status" -ne 0 ]; then
    echo "== server log (last 40 lines)"
    tail -n 40 "$WORK/server.log"
fi
exit "$status"
