#!/usr/bin/env bash
# A bounded schemathesis run against a throwaway `spinaxis serve`: 127.0.0.1, a new
# database in a temporary folder, an admin token, every check (schemathesis's default, not
# `--checks all`, which would override the one check scripts/schemathesis.toml turns off
# for the products and says why), a fixed
# seed and a bounded number of examples per operation. It fails when the server and its
# OpenAPI document disagree (a 5xx, an undocumented status, a schema-invalid request
# accepted, a schema-valid one refused, …).
#
#   scripts/schemathesis.sh                      # the bounded run of scripts/test
#   SCHEMATHESIS_MAX_EXAMPLES=500 SCHEMATHESIS_SEED=7 scripts/schemathesis.sh   # longer
#
# Installs schemathesis from PyPI when it is missing; runs the `spinaxis` binary that
# `cargo test` built.
set -euo pipefail
cd "$(dirname "$0")/.."

MAX_EXAMPLES="${SCHEMATHESIS_MAX_EXAMPLES:-15}"
SEED="${SCHEMATHESIS_SEED:-20260913}"
VERSION=4.32.5

# schemathesis from PyPI, pinned: the user's Python, or a private virtual environment
# under the target folder for a Python that refuses user installs (PEP 668).
st=""
if command -v schemathesis >/dev/null 2>&1 &&
    schemathesis --version 2>/dev/null | grep -q "version $VERSION\$"; then
    st="$(command -v schemathesis)"
else
    venv="${CARGO_TARGET_DIR:-target}/schemathesis-venv"
    if [ ! -x "$venv/bin/schemathesis" ] ||
        ! "$venv/bin/schemathesis" --version 2>/dev/null | grep -q "version $VERSION\$"; then
        python3 -m venv "$venv"
        "$venv/bin/python" -m pip install --quiet "schemathesis==$VERSION"
    fi
    # Absolute: the runs below start from inside a temporary folder.
    st="$(cd "$venv/bin" && pwd)/schemathesis"
fi
"$st" --version >/dev/null || {
    echo "cannot install the PyPI package schemathesis==$VERSION" >&2
    exit 1
}

# The `spinaxis` binary that `cargo test` built (as tests/browser/run.sh finds it: a
# no-op `cargo test --no-run` with scripts/test's target selection names it), so no
# other profile or feature set is compiled. SPINAXIS_BIN overrides it.
BIN_DIR="$(mktemp -d)"
if [ -z "${SPINAXIS_BIN:-}" ]; then
    built="$(cargo test --lib --bins --tests --no-run --message-format=json-render-diagnostics </dev/null |
        python3 -c '
import json, sys
for line in sys.stdin:
    if not line.startswith("{"):
        continue
    m = json.loads(line)
    if (m.get("reason") == "compiler-artifact" and m["target"]["name"] == "spinaxis"
            and "bin" in m["target"]["kind"] and not m["profile"]["test"] and m.get("executable")):
        print(m["executable"])
')"
    if [ -z "$built" ] || [ ! -x "$built" ]; then
        echo "cargo test --no-run named no spinaxis binary" >&2
        exit 1
    fi
    # A private copy: another build may replace the binary while the run goes on.
    cp "$built" "$BIN_DIR/spinaxis"
    SPINAXIS_BIN="$BIN_DIR/spinaxis"
fi
BIN="$SPINAXIS_BIN"
echo "== schemathesis $VERSION against $BIN: seed $SEED, at most $MAX_EXAMPLES examples per operation"

WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() {
    if [ -n "$SERVER_PID" ]; then
        kill "$SERVER_PID" 2>/dev/null || true
        wait "$SERVER_PID" 2>/dev/null || true
    fi
    rm -rf "$WORK" "$BIN_DIR"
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

# The served document against the OpenAPI 3.1 specification's own schema, with an
# independent validator (PyPI openapi-spec-validator, pinned; a private virtual
# environment under the target folder): generated clients refuse an invalid document.
OSV_VERSION=0.7.2
osv_venv="${CARGO_TARGET_DIR:-target}/openapi-spec-validator-venv"
if ! "$osv_venv/bin/python" -c "import openapi_spec_validator" 2>/dev/null; then
    python3 -m venv "$osv_venv"
    "$osv_venv/bin/python" -m pip install --quiet "openapi-spec-validator==$OSV_VERSION"
fi
curl -fs "$BASE/api/v1/openapi.json" >"$WORK/openapi.json"
echo "== openapi-spec-validator $OSV_VERSION on /api/v1/openapi.json"
"$osv_venv/bin/python" - "$WORK/openapi.json" <<'PY'
import json, sys
from openapi_spec_validator import OpenAPIV31SpecValidator
with open(sys.argv[1]) as f:
    doc = json.load(f)
errors = list(OpenAPIV31SpecValidator(doc).iter_errors())
for e in errors[:20]:
    print(f"  {list(e.absolute_path)}: {e.message}")
if errors:
    sys.exit(f"the OpenAPI document is not valid OpenAPI 3.1: {len(errors)} error(s)")
print("  valid OpenAPI 3.1")
PY

status=0
# From inside the temporary folder: schemathesis keeps its example database in the
# working directory (.schemathesis/), which goes with the folder.
CONFIG="$(pwd)/scripts/schemathesis.toml"
run_schemathesis() {
    (cd "$WORK" && "$st" --config-file "$CONFIG" run "$BASE/api/v1/openapi.json" --url "$BASE" \
        --seed "$SEED" --max-examples "$MAX_EXAMPLES" --workers 1 \
        --no-shrink \
        --header "Authorization: Bearer $TOKEN" \
        --request-timeout 30 --suppress-health-check all \
        --report junit --report-dir "$WORK/report" "$@")
}
started=$SECONDS
# Token revocation runs last, on its own: schemathesis takes path values from earlier
# responses (the token list), and once it revokes its own token every later request
# would be a 401.
# schemathesis can stop on an error of its own generator (an "ERRORS" section with a
# "Runtime Error" and no failed check): CPython 3.11's "AST constructor recursion depth
# mismatch", raised when hypothesis parses the source of its strategies in two worker
# threads at once (it stopped a pass and its repeat in a row). One worker thread keeps the
# parser to one thread; a pass that still stops so is run once more. A failed check is
# never repeated.
run_pass() {
    local out="$WORK/pass.log" rc
    set +e
    run_schemathesis "$@" 2>&1 | tee "$out"
    rc=${PIPESTATUS[0]}
    set -e
    if [ "$rc" -ne 0 ] && grep -q "Runtime Error" "$out" && ! grep -q "= FAILURES =" "$out"; then
        echo "== schemathesis stopped on an internal error, no check failed: running the pass once more"
        set +e
        run_schemathesis "$@"
        rc=$?
        set -e
    fi
    return "$rc"
}
# The first pass also runs the stateful phase: sequences of calls that follow the
# document's links (a long computation's 202 to its job, its result and its cancel) and
# the ones schemathesis infers from Location headers. The second pass has one operation
# and no links, so it has no stateful phase.
run_pass --phases examples,coverage,fuzzing,stateful --exclude-path '/api/v1/tokens/{name}' || status=$?
run_pass --phases examples,coverage,fuzzing --include-path '/api/v1/tokens/{name}' || status=$?
echo "== schemathesis: $((SECONDS - started)) s"
if [ -n "${SCHEMATHESIS_SERVER_LOG:-}" ]; then
    cp "$WORK/server.log" "$SCHEMATHESIS_SERVER_LOG"
fi
if [ "$status" -ne 0 ]; then
    echo "== server log (last 40 lines; SCHEMATHESIS_SERVER_LOG=FILE keeps all of it)"
    tail -n 40 "$WORK/server.log"
fi
exit "$status"
