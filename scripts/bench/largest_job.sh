#!/usr/bin/env bash
# Peak server memory during the largest job the server allows: a 3-axis
# recording re-analysed with 100 000 frames per axis (300 000 in all, the
# per-job cap), through a real release server on loopback. Prints the
# server's resident memory before, its peak (VmHWM) and the job's time.
#
#   scripts/bench/largest_job.sh            # 20 s frames (heavy frames)
#   FRAME_S=0.064 scripts/bench/largest_job.sh   # 64-sample frames
#   GYROCAST_BIN=path/to/gyrocast ...        # skip the build
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ -z "${GYROCAST_BIN:-}" ]]; then
    cargo build --release --quiet
    GYROCAST_BIN=target/release/gyrocast
fi
bin="$(realpath "$GYROCAST_BIN")"
work="$(mktemp -d)"
port="${PORT:-18190}"
base="http://127.0.0.1:$port"
frame_s="${FRAME_S:-20}"
pid=""
cleanup() { [[ -n "$pid" ]] && kill "$pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT

# frame length + 99 999 one-sample steps: exactly 100 000 frames per axis.
rate=1000
len=$(python3 -c "print(round($frame_s*$rate))")
duration=$(python3 -c "print(($len + 99999) / $rate)")
"$bin" simulate --out "$work/run.csv" --rate $rate --duration-s "$duration" --axes x,y,z \
    --n 0.01 --b 0.005 --seed 3 >/dev/null
GYROCAST_LOG=warn "$bin" serve --addr "127.0.0.1:$port" --db "sqlite://$work/j.db" 2>"$work/log" &
pid=$!
for _ in $(seq 1 100); do curl -fsS "$base/readyz" >/dev/null 2>&1 && break; sleep 0.1; done
wait_batch_or_job() { # path: until its status is final
    while :; do
        st="$(curl -fsS "$base$1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')"
        [[ "$st" == queued || "$st" == running ]] || break
        sleep 0.5
    done
}
curl -fsS -o /dev/null -X POST -H 'Content-Type: text/csv' --data-binary @"$work/run.csv" \
    "$base/v1/gyros/SN-MAX/runs?sample_rate_hz=$rate&input=rate&unit=deg/s&frame_s=$frame_s"
wait_batch_or_job /v1/jobs/1
rss_before=$(awk '/VmRSS/ {print $2}' /proc/$pid/status)
start=$(date +%s.%N)
curl -fsS -o /dev/null -X POST "$base/v1/gyros/SN-MAX/reanalyze?step_s=0.001&frame_s=$frame_s"
wait_batch_or_job /v1/batches/1
end=$(date +%s.%N)
status="$(curl -fsS "$base/v1/jobs/2" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')"
frames="$(curl -fsS "$base/v1/gyros/SN-MAX/coefficients?axis=x&coef=N" | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["points"]))')"
hwm=$(awk '/VmHWM/ {print $2}' /proc/$pid/status)
echo "frame_s=$frame_s s, $duration s at $rate Hz x 3 axes: job $status, history of axis x holds $frames points"
echo "server RSS before the job: $((rss_before / 1024)) MiB; peak (VmHWM) over the whole run: $((hwm / 1024)) MiB"
python3 -c "print(f'job time: {$end - $start:.1f} s')"
