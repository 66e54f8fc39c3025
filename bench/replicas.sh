#!/usr/bin/env bash
# PostgreSQL against SQLite, and two replicas against one, on loopback, side by side
# in one run, each step bounded in time:
#  1. lookups, 32 keep-alive connections (wrk, 10 s after 2 s unmeasured: the
#     steady state, not the first fill of the caches): imucald on an SQLite file,
#     then on PostgreSQL (the servers and PostgreSQL on the first half of the cores,
#     wrk on the other half, as bench/load.sh);
#  2. uploads, 8 clients of 10 new runs each: SQLite, then PostgreSQL; uploads per
#     second, median and p99 of the answers;
#  3. through haproxy (deploy/haproxy/haproxy.cfg), on PostgreSQL: lookups (wrk) and
#     uploads with one replica, then with two (unpinned: every process on every core);
#  4. how long a change takes to reach the other replica: a run uploaded through one,
#     the other's lookup polled until it serves it (50 changes).
# Usage: bench/replicas.sh [BUILD_DIR]   (needs wrk: make bench-deps; PostgreSQL and
# haproxy: make test-deps)
set -euo pipefail
build=${1:-build}
work=$(mktemp -d)
chmod 755 "$work"  # the PostgreSQL server runs as the user postgres when root starts it
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  bash tests/server/test_postgres.sh stop "$work/pg" || true
  rm -rf "$work"
}
trap cleanup EXIT
cd "$(dirname "$0")/.."

cores=$(nproc)
server_cpus=0-$(( cores / 2 - 1 < 0 ? 0 : cores / 2 - 1 ))
client_cpus=$(( cores / 2 ))-$(( cores - 1 ))
[ "$cores" -ge 2 ] || { server_cpus=0; client_cpus=0; }
all_cpus=0-$(( cores - 1 ))
wrk_threads=$(( cores / 2 > 0 ? cores / 2 : 1 ))

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

taskset -c "$server_cpus" bash tests/server/test_postgres.sh start "$work/pg" >/dev/null
base=$(cat "$work/pg/uri")
psql "$base/postgres" -qX -c "CREATE DATABASE bench" >/dev/null
pg="$base/bench"
sqlite="$work/imucal.db"

# serve NAME CPUS DB [PORT]: starts imucald, waits until it listens; sets port.
serve() {
  local log="$work/$1.log"
  taskset -c "$2" "$build/server/imucald" serve --db "$3" --listen "127.0.0.1:${4:-0}" 2>"$log" &
  pids+=("$!")
  eval "pid_$1=$!"
  for _ in $(seq 200); do
    port=$(grep -o '"address":"http://127.0.0.1:[0-9]*' "$log" | grep -o '[0-9]*$' || true)
    [ -n "$port" ] && return 0
    sleep 0.05
  done
  echo "imucald $1 did not start: $(cat "$log")" >&2
  exit 1
}
stop() { kill "$(eval echo "\$pid_$1")"; wait "$(eval echo "\$pid_$1")" 2>/dev/null || true; }

lookup="/v1/devices/SIM00001/calibration"
wrk_line() {  # wrk_line CPUS URL KEY: "N req/s, p99 X" of 10 s at 32 connections, after 2 s unmeasured
  taskset -c "$1" wrk -t"$wrk_threads" -c32 -d2s -H "Authorization: Bearer $3" "$2" >/dev/null
  taskset -c "$1" wrk -t"$wrk_threads" -c32 -d10s --latency -H "Authorization: Bearer $3" "$2" \
    >"$work/wrk.txt"
  local errors
  errors=$(grep -E "Non-2xx|Socket errors" "$work/wrk.txt" | tr -s ' ' | tr '\n' ';' || true)
  echo "$(awk '/Requests\/sec/ {print $2}' "$work/wrk.txt") req/s, p99 $(awk '$1 == "99%" {print $2}' "$work/wrk.txt")${errors:+ ($errors)}"
}

for engine in sqlite pg; do
  db=${!engine}
  eval "key_$engine=\$(\"$build/server/imucald\" keys add --db \"$db\" --scope admin 2>/dev/null)"
  key=$(eval echo "\$key_$engine")
  serve "$engine" "$server_cpus" "$db"
  "$build/cli/imucal" simulate --out "$work/run" --seed 1 >/dev/null
  IMUCAL_KEY=$key "$build/cli/imucal" upload --server "http://127.0.0.1:$port" "$work"/run/*.txt >/dev/null
  eval "port_$engine=$port"
done

echo "== 1. lookups, 32 keep-alive connections, 10 s (servers and PostgreSQL on cpus $server_cpus, wrk on $client_cpus)"
for engine in sqlite pg; do
  echo "$engine: $(wrk_line "$client_cpus" "http://127.0.0.1:$(eval echo "\$port_$engine")$lookup" "$(eval echo "\$key_$engine")")"
done

echo "== 2. uploads, 8 clients x 10 new runs (20 s recordings)"
for engine in sqlite pg; do
  echo "$engine: $(taskset -c "$client_cpus" "$build/bench/service_load" uploads \
    --server "http://127.0.0.1:$(eval echo "\$port_$engine")" --key "$(eval echo "\$key_$engine")" \
    --clients 8 --runs-each 10)"
done
stop sqlite
stop pg

echo "== 3. through haproxy on PostgreSQL, one replica then two (every process on cpus $all_cpus)"
a=$(free_port); b=$(free_port); lb=$(free_port)
serve a "$all_cpus" "$pg" "$a"
serve b "$all_cpus" "$pg" "$b"
for replicas in 1 2; do
  # One replica: both of haproxy's servers are replica a.
  second=$([ "$replicas" = 2 ] && echo "$b" || echo "$a")
  IMUCAL_LB_LISTEN="127.0.0.1:$lb" IMUCALD_A="127.0.0.1:$a" IMUCALD_B="127.0.0.1:$second" \
    haproxy -db -f deploy/haproxy/haproxy.cfg 2>"$work/haproxy.log" &
  hp=$!
  for _ in $(seq 100); do curl -sf "http://127.0.0.1:$lb/readyz" >/dev/null 2>&1 && break; sleep 0.1; done
  echo "$replicas replica(s), lookups: $(wrk_line "$all_cpus" "http://127.0.0.1:$lb$lookup" "$key_pg")"
  echo "$replicas replica(s), uploads: $("$build/bench/service_load" uploads --server "http://127.0.0.1:$lb" \
    --key "$key_pg" --clients 8 --runs-each 10 --first-seed $((10000000 * replicas)))"
  kill "$hp"; wait "$hp" 2>/dev/null || true
done

echo "== 4. a change through one replica, seen by the other"
"$build/bench/service_load" propagation --server "http://127.0.0.1:$a" --other "http://127.0.0.1:$b" \
  --key "$key_pg" --rounds 50
