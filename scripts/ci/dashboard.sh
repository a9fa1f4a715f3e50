#!/usr/bin/env bash
# The dashboard as a new user sees it, in headless Chromium (Debian's
# chromium package): a live server with three simulated gyros, one of them
# drifting fast. Checks that the fleet table lists every gyro with the
# drifting one first (sorted by risk), that the gyro and run pages render
# their SVG charts with labelled axes and units, and that the browser
# console stays free of errors. Screenshots go to target/dashboard/.
#
#   scripts/ci/dashboard.sh      # uses target/release/gyrocast, else target/debug/gyrocast
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT="$PWD"
PORT="${DASH_PORT:-18095}"
BASE="http://127.0.0.1:$PORT"
OUT="$ROOT/target/dashboard"
if [[ -z "${GYROCAST_BIN:-}" ]]; then
    if [[ -x target/release/gyrocast ]]; then GYROCAST_BIN=target/release/gyrocast
    else GYROCAST_BIN=target/debug/gyrocast
    fi
fi
BIN="$(realpath "$GYROCAST_BIN")"
CHROMIUM="${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}"
if [[ -z "$CHROMIUM" ]]; then
    echo "chromium not found (apt-get install chromium)"; exit 1
fi

WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() {
    [[ -n "$SERVER_PID" ]] && kill "$SERVER_PID" 2>/dev/null || true
    rm -rf "$WORK"
}
trap cleanup EXIT
mkdir -p "$OUT"

GYROCAST_LOG=warn "$BIN" serve --addr "127.0.0.1:$PORT" --db "sqlite://$WORK/d.db" >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
for _ in $(seq 1 100); do
    curl -fsS "$BASE/readyz" >/dev/null 2>&1 && break
    sleep 0.1
done

# Six 10-minute runs a day apart per gyro. SN-STEADY-1/2 keep N = 0.05
# deg/sqrt(h); SN-DRIFT's N grows 40 % per run.
upload() { # serial day n seed
    "$BIN" simulate --out "$WORK/r.f64le" --rate 100 --duration-s 600 --axes x,y \
        --n "$3" --b 0.01 --seed "$4" >/dev/null
    curl -fsS -o /dev/null -X POST -H 'Content-Type: application/octet-stream' \
        --data-binary @"$WORK/r.f64le" \
        "$BASE/v1/gyros/$1/runs?sample_rate_hz=100&input=rate&unit=deg/s&format=f64le&axes=2&started_at=2026-03-0$2T08:00:00Z"
}
n=0.05
for day in 1 2 3 4 5 6; do
    upload SN-STEADY-1 "$day" 0.05 "$((10 + day))"
    upload SN-STEADY-2 "$day" 0.05 "$((20 + day))"
    upload SN-DRIFT "$day" "$n" "$((30 + day))"
    n=$(python3 -c "print(round($n * 1.4, 6))")
done
for _ in $(seq 1 600); do
    busy=$(curl -fsS "$BASE/v1/jobs?status=queued"; curl -fsS "$BASE/v1/jobs?status=running")
    [[ "$busy" != *'"id"'* ]] && break
    sleep 0.2
done

browse() { # name hash
    "$CHROMIUM" --headless --no-sandbox --disable-gpu --no-first-run \
        --user-data-dir="$WORK/profile-$1" --enable-logging=stderr --v=0 \
        --window-size=1280,1000 --virtual-time-budget=20000 \
        --dump-dom "$BASE/$2" >"$OUT/$1.html" 2>"$OUT/$1.console.log" || true
    "$CHROMIUM" --headless --no-sandbox --disable-gpu --no-first-run \
        --user-data-dir="$WORK/profile-$1-shot" \
        --window-size=1280,1000 --virtual-time-budget=20000 \
        --screenshot="$OUT/$1.png" "$BASE/$2" >/dev/null 2>&1 || true
}
fail=0
check() { # what file pattern
    if grep -qE -- "$3" "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi
}

browse fleet "#/"
check "fleet page finished loading" "$OUT/fleet.html" 'data-ready="yes"'
for s in SN-STEADY-1 SN-STEADY-2 SN-DRIFT; do
    check "fleet table lists $s" "$OUT/fleet.html" "data-serial=\"$s\""
done
check "fleet times read as minutes in UTC" "$OUT/fleet.html" '<td class="text">2026-03-06 [0-9]{2}:[0-9]{2} UTC</td>'
if grep -qE '<th[^>]*>N \(deg/√h\)</th>' "$OUT/fleet.html"; then
    echo "FAILED: the fleet table ranks N and shows it twice"; fail=1
else
    echo "ok: the ranked coefficient has one column"
fi
check "fleet table says which model auto chose" "$OUT/fleet.html" '<td class="text">(mean|linear|shift|classic|improved)</td>'
first=$(grep -oE 'data-serial="[^"]+"' "$OUT/fleet.html" | head -1)
if [[ "$first" == 'data-serial="SN-DRIFT"' ]]; then echo "ok: the drifting gyro is first by risk"
else echo "FAILED: first row is $first, not SN-DRIFT"; fail=1; fi

browse gyro "#/gyro/SN-DRIFT"
check "gyro page finished loading" "$OUT/gyro.html" 'data-ready="yes"'
check "gyro page counts its runs in words" "$OUT/gyro.html" '6 runs; last started 2026-03-06 [0-9]{2}:[0-9]{2} UTC'
check "gyro page has forecast charts" "$OUT/gyro.html" '<svg'
check "forecast chart axis carries its unit" "$OUT/gyro.html" 'N \(deg/√h\)'
check "forecast legend has C and P" "$OUT/gyro.html" 'C = [0-9]'
check "forecast chart shows its 80 % interval" "$OUT/gyro.html" '80 % prediction interval'

browse run "#/run/1"
check "run page finished loading" "$OUT/run.html" 'data-ready="yes"'
check "run page has the Allan chart" "$OUT/run.html" 'σ\(τ\) \(deg/h\)'
check "Allan chart tau axis in s" "$OUT/run.html" 'τ \(s\)'

for page in fleet gyro run; do
    if grep -E 'CONSOLE|Uncaught|Failed to load resource' "$OUT/$page.console.log" | grep -vE 'CONSOLE\([0-9]+\)\] "(\[info\]|info)' >"$WORK/errors" && [[ -s "$WORK/errors" ]]; then
        echo "FAILED: console messages on the $page page:"; cat "$WORK/errors"; fail=1
    else
        echo "ok: no console errors on the $page page"
    fi
done

# The same pages on a server that requires keys, driven through the key
# prompt by playwright-core (from the npm registry) over the same chromium.
KPORT=$((PORT + 1))
KBASE="http://127.0.0.1:$KPORT"
KEY="$("$BIN" keys create --role read --label dashboard --db "sqlite://$WORK/k.db" 2>/dev/null)"
WKEY="$("$BIN" keys create --role write --label seed --db "sqlite://$WORK/k.db" 2>/dev/null)"
GYROCAST_LOG=warn "$BIN" serve --addr "127.0.0.1:$KPORT" --db "sqlite://$WORK/k.db" >"$WORK/kserver.log" 2>&1 &
KSERVER_PID=$!
for _ in $(seq 1 100); do curl -fsS "$KBASE/readyz" >/dev/null 2>&1 && break; sleep 0.1; done
for day in 1 2; do
    "$BIN" simulate --out "$WORK/k.f64le" --rate 100 --duration-s 600 --axes x --n 0.05 --seed "$day" >/dev/null
    curl -fsS -o /dev/null -X POST -H "Authorization: Bearer $WKEY" -H 'Content-Type: application/octet-stream' \
        --data-binary @"$WORK/k.f64le" \
        "$KBASE/v1/gyros/SN-KEYED/runs?sample_rate_hz=100&input=rate&unit=deg/s&format=f64le&started_at=2026-03-0${day}T08:00:00Z"
done
for _ in $(seq 1 300); do
    busy=$(curl -fsS -H "Authorization: Bearer $KEY" "$KBASE/v1/jobs?status=queued"; curl -fsS -H "Authorization: Bearer $KEY" "$KBASE/v1/jobs?status=running")
    [[ "$busy" != *'"id"'* ]] && break
    sleep 0.2
done
mkdir -p "$WORK/pw"
cp scripts/ci/dashboard_keyed.mjs "$WORK/pw/"
if (cd "$WORK/pw" && npm install --no-save --no-audit --no-fund --silent playwright-core@1 >/dev/null 2>&1); then
    CHROMIUM="$CHROMIUM" node "$WORK/pw/dashboard_keyed.mjs" "$KBASE" "$KEY" "$OUT" || fail=1
else
    echo "FAILED: npm install playwright-core"; fail=1
fi
kill "$KSERVER_PID" 2>/dev/null || true

ls -la "$OUT"/*.png 2>/dev/null || echo "(no screenshots were written)"
exit "$fail"
