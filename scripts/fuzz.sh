#!/usr/bin/env bash
# Coverage-guided fuzzing of the records CSV and JSON parsers, date parsing and the AEM
# writer (fuzz/, cargo-fuzz with libFuzzer) on the stable toolchain: no sanitizer, and
# RUSTC_BOOTSTRAP=1 for the one unstable flag cargo-fuzz passes to rustc.
#
#   scripts/fuzz.sh                    # smoke run: FUZZ_SECONDS (default 10) per target
#   FUZZ_SECONDS=600 scripts/fuzz.sh   # longer
#   FUZZ_SECONDS=3600 scripts/fuzz.sh dates aem_writer   # chosen targets
#
# The targets' properties are in fuzz/checks/, shared with the stable-toolchain smoke run
# of the test command (tests/fuzz, SPINAXIS_FUZZ_SECONDS per target). A crash leaves its
# input in fuzz/artifacts/<target>/ and fails the run; copy it to
# fuzz/regressions/<target>/ (tests/fuzz runs every file there) before fixing the code.
# Installs cargo-fuzz from crates.io when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET="${FUZZ_SECONDS:-10}"
TARGETS=("$@")
if [ "${#TARGETS[@]}" -eq 0 ]; then
    TARGETS=(records_csv records_json dates aem_writer)
fi

if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install --locked cargo-fuzz
fi

export RUSTC_BOOTSTRAP=1
# Its own target folder: the instrumented release build shares nothing with the tests.
export CARGO_TARGET_DIR="${FUZZ_TARGET_DIR:-${CARGO_TARGET_DIR:-target}/fuzz}"
for t in "${TARGETS[@]}"; do
    echo "== fuzz $t for ${SECONDS_PER_TARGET} s"
    mkdir -p "fuzz/corpus/$t"
    log="$(mktemp)"
    status=0
    cargo fuzz run --sanitizer none "$t" "fuzz/corpus/$t" -- \
        -max_total_time="$SECONDS_PER_TARGET" -seed=1 -print_final_stats=1 >"$log" 2>&1 || status=$?
    grep -E "stat::number_of_executed_units|DONE|panicked|Test unit written|SUMMARY|^error" "$log" || true
    if [ "$status" -ne 0 ]; then
        tail -n 40 "$log"
        rm -f "$log"
        echo "fuzz target $t failed (its input is in fuzz/artifacts/$t/)"
        exit 1
    fi
    rm -f "$log"
done
