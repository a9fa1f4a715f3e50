#!/usr/bin/env bash
# API contract fuzzing: schemathesis with every check against openapi.yaml
# and a live server on a throw-away database. Fails on any failure (5xx,
# response not matching its schema, undocumented status, accepted invalid
# or rejected valid data, ignored auth, ...).
#
#   scripts/ci/schemathesis.sh        # uses target/release/gyrocast, else
#                                     # target/debug/gyrocast, else builds
#
# Environment (all optional):
#   GYROCAST_BIN     binary to test (default: see above)
#   ST_SPEC          the OpenAPI document (default openapi.yaml)
#   ST_PORT          loopback port (default 18080)
#   ST_SEED          schemathesis seed (default 1)
#   ST_MAX_EXAMPLES  test cases per operation and phase (default 100)
#   ST_AUTH          1 (default): make an admin key and send it; 0: keyless (open) server
#   ST_DEEP          1 (default): ids, serials and axes also drawn from the seeded data
#   ST_ACCEPT_422    1 (default): 422 (schema-valid but unprocessable: a body too
#                    short for a frame, a unit that does not fit `input`, a
#                    holdout longer than the history) counts as accepting valid data
#   ST_TIMEOUT       seconds before the schemathesis run is killed (default 1200)
#   ST_VERSION       schemathesis version for pip (default 4.32.5)
#   ST_VENV          where schemathesis is installed (default .schemathesis-venv)
#   ST_REPORT_DIR    JUnit and NDJSON reports (default target/schemathesis)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT="$PWD"

PORT="${ST_PORT:-18080}"
SEED="${ST_SEED:-1}"
MAX_EXAMPLES="${ST_MAX_EXAMPLES:-100}"
ST_VERSION="${ST_VERSION:-4.32.5}"
VENV="${ST_VENV:-$ROOT/.schemathesis-venv}"
REPORT_DIR="${ST_REPORT_DIR:-$ROOT/target/schemathesis}"
SPEC="$(realpath "${ST_SPEC:-openapi.yaml}")"
if [[ -z "${GYROCAST_BIN:-}" ]]; then
    if [[ -x target/release/gyrocast ]]; then GYROCAST_BIN=target/release/gyrocast
    elif [[ -x target/debug/gyrocast ]]; then GYROCAST_BIN=target/debug/gyrocast
    else GYROCAST_BIN=target/release/gyrocast
    fi
fi
BIN="$(realpath -m "$GYROCAST_BIN")"
BASE="http://127.0.0.1:${PORT}"

if [[ ! -x "$BIN" ]]; then
    echo "== cargo build --release"
    cargo build --release
fi
if [[ ! -x "$VENV/bin/schemathesis" ]]; then
    echo "== pip install schemathesis==$ST_VERSION"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet "schemathesis==$ST_VERSION"
fi
"$VENV/bin/schemathesis" --version

WORK="$(mktemp -d)"
DB="sqlite://$WORK/st.db"
SERVER_PID=""
cleanup() {
    if [[ -n "$SERVER_PID" ]] && kill -0 "$SERVER_PID" 2>/dev/null; then
        kill "$SERVER_PID" 2>/dev/null || true
        wait "$SERVER_PID" 2>/dev/null || true
    fi
    rm -rf "$WORK"
}
trap cleanup EXIT

echo "== gyrocast serve on $BASE ($DB)"
GYROCAST_LOG="${GYROCAST_LOG:-warn}" "$BIN" serve --addr "127.0.0.1:$PORT" --db "$DB" \
    >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
for _ in $(seq 1 100); do
    curl -fsS "$BASE/readyz" >/dev/null 2>&1 && break
    kill -0 "$SERVER_PID" 2>/dev/null || { cat "$WORK/server.log"; exit 1; }
    sleep 0.1
done
curl -fsS "$BASE/readyz" >/dev/null

CURL_AUTH=()
export GYROCAST_ST_KEY=""
if [[ "${ST_AUTH:-1}" == 1 ]]; then
    GYROCAST_ST_KEY="$("$BIN" keys create --role admin --label schemathesis --db "$DB" 2>/dev/null)"
    CURL_AUTH=(-H "Authorization: Bearer $GYROCAST_ST_KEY")
fi

echo "== seeding: gyros SN1 (two runs) and SN2 (one run)"
upload() { # serial seed
    "$BIN" simulate --out "$WORK/run-$2.csv" --rate 100 --duration-s 600 --axes x,y \
        --n 0.005 --b 0.003 --drift N=linear:0.008 --seed "$2" >/dev/null
    curl -fsS -o /dev/null "${CURL_AUTH[@]}" -X POST -H 'Content-Type: text/csv' \
        --data-binary @"$WORK/run-$2.csv" \
        "$BASE/v1/gyros/$1/runs?sample_rate_hz=100&input=rate&unit=deg/s&frame_s=20"
}
upload SN1 1
upload SN1 2
upload SN2 3
for _ in $(seq 1 300); do
    pending=$(curl -fsS "${CURL_AUTH[@]}" "$BASE/v1/jobs?status=queued"; \
              curl -fsS "${CURL_AUTH[@]}" "$BASE/v1/jobs?status=running")
    [[ "$pending" != *'"id"'* ]] && break
    sleep 0.2
done
[[ "$(curl -fsS "${CURL_AUTH[@]}" "$BASE/v1/jobs?status=succeeded")" == *'"run_id":3'* ]] || {
    echo "seeding failed"; curl -sS "${CURL_AUTH[@]}" "$BASE/v1/jobs"; exit 1; }

CONFIG="$WORK/schemathesis.toml"
{
    echo '[cache]'
    echo 'enabled = false'
    if [[ "${ST_AUTH:-1}" == 1 ]]; then
        echo '[auth.openapi.bearerKey]'
        echo 'bearer = "${GYROCAST_ST_KEY}"'
    fi
    if [[ "${ST_ACCEPT_422:-1}" == 1 ]]; then
        echo '[checks.positive_data_acceptance]'
        echo 'expected-statuses = ["2xx", "3xx", "401", "403", "404", "409", "422", "429", "5xx"]'
        # Refusals no schema can state, each a 400 naming its parameter:
        # reanalysis steps shorter than a sample of the stored runs, or
        # over the frame cap for them; callback targets the operator's
        # webhook policy refuses (0.0.0.0, private networks ...).
        for op in reanalyzeGyro uploadRun; do
            echo '[[operations]]'
            echo "include-operation-id = \"$op\""
            echo 'checks.positive_data_acceptance.expected-statuses = ["2xx", "3xx", "400", "401", "403", "404", "409", "422", "429", "5xx"]'
        done
    fi
    if [[ "${ST_DEEP:-1}" == 1 ]]; then
        cat <<'EOF'
[dictionaries]
serials = { values = ["SN1", "SN2"] }
ids = { values = [1, 2, 3] }
axes = { values = ["x", "y"] }
[parameters]
"path.serial" = { dictionary = "serials", probability = 0.6 }
"query.serial" = { dictionary = "serials", probability = 0.6 }
"path.id" = { dictionary = "ids", probability = 0.6 }
"query.axis" = { dictionary = "axes", probability = 0.6 }
EOF
    fi
} >"$CONFIG"

echo "== schemathesis run (all checks, seed $SEED, max $MAX_EXAMPLES examples)"
mkdir -p "$REPORT_DIR"
rc=0
(cd "$WORK" && timeout "${ST_TIMEOUT:-1200}" "$VENV/bin/schemathesis" --config-file "$CONFIG" run "$SPEC" \
    --url "$BASE" \
    --checks all \
    --phases examples,coverage,fuzzing,stateful \
    --max-examples "$MAX_EXAMPLES" \
    --seed "$SEED" \
    --generation-database none \
    --continue-on-failure \
    --workers 1 \
    --request-timeout 30 \
    --no-color \
    --report junit,ndjson --report-dir "$REPORT_DIR") || rc=$?

if ! kill -0 "$SERVER_PID" 2>/dev/null; then
    echo "gyrocast exited during the run:"; cat "$WORK/server.log"; exit 1
fi
if grep -q 'panicked' "$WORK/server.log"; then
    echo "gyrocast panicked during the run:"; grep -A5 'panicked' "$WORK/server.log"; rc=1
fi
exit "$rc"
