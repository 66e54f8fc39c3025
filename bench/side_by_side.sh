#!/usr/bin/env bash
# Two imucald binaries side by side in one run, each on a fresh SQLite store on
# loopback, in the order A B A B: lookup throughput (wrk, 32 keep-alive
# connections, 10 s, server on the first core and wrk on the second) and upload
# latency (bench/service_latency: 30 six-position uploads, 2000 lookups on one
# connection). For "no worse than before" checks of a change.
# Usage: bench/side_by_side.sh OLD_IMUCALD NEW_IMUCALD [BUILD_DIR]   (needs wrk)
set -euo pipefail
old=$1
new=$2
build=${3:-build}
work=$(mktemp -d)
pid=
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
"$build/cli/imucal" simulate --out "$work/run" --seed 1 >/dev/null
round() {
  local name=$1 imucald=$2 port=18740
  rm -f "$work"/s.db*
  local key
  key=$("$imucald" keys add --db "$work/s.db" --scope admin 2>/dev/null)
  taskset -c 0 "$imucald" serve --db "$work/s.db" --listen "127.0.0.1:$port" 2>/dev/null &
  pid=$!
  for _ in $(seq 50); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
  IMUCAL_KEY=$key "$build/cli/imucal" upload --server "http://127.0.0.1:$port" --latitude-deg 52.239 \
    "$work"/run/*.txt >/dev/null
  taskset -c 1 wrk -t1 -c32 -d10s --latency -H "Authorization: Bearer $key" \
    "http://127.0.0.1:$port/v1/devices/SIM00001/calibration" >"$work/wrk.txt"
  local rps p99
  rps=$(awk '/Requests\/sec/ {print $2}' "$work/wrk.txt")
  p99=$(awk '$1 == "99%" {print $2}' "$work/wrk.txt")
  echo "$name lookups: $rps req/s, p99 $p99"
  "$build/bench/service_latency" --server "http://127.0.0.1:$port" --key "$key" --uploads 30 \
    --lookups 2000 | sed "s/^/$name /"
  kill "$pid"
  wait "$pid" 2>/dev/null || true
  pid=
}
round old "$old"
round new "$new"
round old "$old"
round new "$new"
