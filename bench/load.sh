#!/usr/bin/env bash
# Load and crash tests of the service, on loopback, each bounded in time:
#  1. calibration lookups, 32 keep-alive connections (wrk, 10 s), beside nginx with
#     one worker serving the same JSON body as a static file, in the same run. The
#     servers run on the first half of the cores and wrk on the other half: sharing
#     cores, the load generator's own scheduling is most of the tail it measures;
#  5. how long imucald takes to stop on SIGTERM (the container allows 10 s);
#  2. a lookup on a new connection while 200 idle keep-alive connections are held;
#  3. 8 clients uploading new runs for 60 s while 4 others read: no 5xx, server peak RSS;
#  4. kill -9 of the server while 8 clients upload; after a restart: integrity_check,
#     every upload answered 201 present with its content hash, no run without its
#     calibration.
# Usage: bench/load.sh [BUILD_DIR]   (needs wrk, nginx, sqlite3: make bench-deps)
set -euo pipefail
build=${1:-build}
work=$(mktemp -d)
db="$work/imucal.db"
pids=()
cleanup() {
  # TERM, not KILL: nginx's master then takes its worker down with it.
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

cores=$(nproc)
server_cpus=0-$(( cores / 2 - 1 < 0 ? 0 : cores / 2 - 1 ))
client_cpus=$(( cores / 2 ))-$(( cores - 1 ))
[ "$cores" -ge 2 ] || { server_cpus=0; client_cpus=0; }

start_server() {  # sets server_pid and port
  : >"$work/server.log"
  taskset -c "$server_cpus" "$build/server/imucald" serve --db "$db" --listen 127.0.0.1:0 \
    2>"$work/server.log" &
  server_pid=$!
  pids+=("$server_pid")
  for _ in $(seq 100); do
    port=$(grep -o 'http://127.0.0.1:[0-9]*' "$work/server.log" | grep -o '[0-9]*$' || true)
    [ -n "$port" ] && return 0
    sleep 0.05
  done
  echo "imucald did not start" >&2
  exit 1
}

key=$("$build/server/imucald" keys add --db "$db" --scope admin 2>/dev/null)
start_server
"$build/cli/imucal" simulate --out "$work/run" --seed 1 >/dev/null
IMUCAL_KEY=$key "$build/cli/imucal" upload --server "http://127.0.0.1:$port" "$work"/run/*.txt >/dev/null
lookup="/v1/devices/SIM00001/calibration"

echo "== 1. lookups, 32 keep-alive connections, 10 s (servers on cpus $server_cpus, wrk on $client_cpus)"
mkdir -p "$work/www/v1/devices/SIM00001" "$work/nginx"
curl -sf -H "Authorization: Bearer $key" "http://127.0.0.1:$port$lookup" >"$work/www$lookup"
nginx_port=$((port + 1))
cat >"$work/nginx/nginx.conf" <<CONF
worker_processes 1;
daemon off;
pid $work/nginx/pid;
error_log $work/nginx/error.log;
events { worker_connections 1024; }
http {
  access_log off;
  client_body_temp_path $work/nginx; proxy_temp_path $work/nginx; fastcgi_temp_path $work/nginx;
  uwsgi_temp_path $work/nginx; scgi_temp_path $work/nginx;
  server { listen 127.0.0.1:$nginx_port; root $work/www; default_type application/json; }
}
CONF
taskset -c "$server_cpus" nginx -c "$work/nginx/nginx.conf" &
pids+=("$!")
sleep 0.5
wrk_threads=$(( cores / 2 > 0 ? cores / 2 : 1 ))
taskset -c "$client_cpus" wrk -t"$wrk_threads" -c32 -d10s --latency \
  -H "Authorization: Bearer $key" "http://127.0.0.1:$port$lookup" >"$work/wrk_imucal.txt"
taskset -c "$client_cpus" wrk -t"$wrk_threads" -c32 -d10s --latency \
  "http://127.0.0.1:$nginx_port$lookup" >"$work/wrk_nginx.txt"
rps() { awk '/Requests\/sec/ {print $2}' "$1"; }
p99() { awk '$1 == "99%" {print $2}' "$1"; }
echo "imucald: $(rps "$work/wrk_imucal.txt") req/s, p99 $(p99 "$work/wrk_imucal.txt")"
echo "nginx:   $(rps "$work/wrk_nginx.txt") req/s, p99 $(p99 "$work/wrk_nginx.txt")"
awk -v a="$(rps "$work/wrk_imucal.txt")" -v b="$(rps "$work/wrk_nginx.txt")" \
  'BEGIN {printf "ratio:   %.2f of nginx (target >= 0.5)\n", a / b}'
grep -E "Non-2xx|Socket errors" "$work/wrk_imucal.txt" || true

echo "== 2. 200 idle keep-alive connections"
"$build/bench/service_load" idle --server "http://127.0.0.1:$port" --key "$key" --connections 200

echo "== 3. 8 uploaders for 60 s while 4 clients read"
kill "$server_pid"; wait "$server_pid" 2>/dev/null || true
start_server
"$build/bench/service_load" mixed --server "http://127.0.0.1:$port" --key "$key" --seconds 60 \
  --uploaders 8 --readers 4 >"$work/mixed.txt" || echo "FAILED: answers of 500 or more"
echo "server peak RSS: $(awk '/VmHWM/ {printf "%.1f MB", $2 / 1024}' /proc/$server_pid/status) (target < 150 MB)"

echo "== 4. kill -9 while 8 clients upload"
"$build/bench/service_load" mixed --server "http://127.0.0.1:$port" --key "$key" --seconds 8 \
  --uploaders 8 --readers 0 --first-seed 90000000 >"$work/crash.txt" 2>"$work/crash.err" &
load_pid=$!
sleep 4
kill -9 "$server_pid"
wait "$load_pid" 2>/dev/null || true
start_server
cat "$work/crash.err"
stored=$(grep -c '^stored' "$work/crash.txt" || true)
missing=0
while read -r _ run_id sha; do
  found=$(sqlite3 "$db" "SELECT COUNT(*) FROM runs r JOIN calibrations c USING (run_id) \
    WHERE r.run_id = $run_id AND r.content_sha256 = '$sha'")
  [ "$found" = 1 ] || missing=$((missing + 1))
done < <(grep '^stored' "$work/crash.txt")
echo "integrity_check: $(sqlite3 "$db" 'PRAGMA integrity_check')"
echo "answered 201 before the kill: $stored; missing after restart: $missing"
echo "runs without a calibration: $(sqlite3 "$db" \
  'SELECT COUNT(*) FROM runs WHERE run_id NOT IN (SELECT run_id FROM calibrations)')"
echo "runs without six positions: $(sqlite3 "$db" \
  'SELECT COUNT(*) FROM runs WHERE (SELECT COUNT(*) FROM positions p WHERE p.run_id = runs.run_id) != 6')"

echo "== 5. SIGTERM"
start_ns=$(date +%s%N)
kill -TERM "$server_pid"
wait "$server_pid" 2>/dev/null || true
echo "stopped $(( ($(date +%s%N) - start_ns) / 1000000 )) ms after SIGTERM (the container allows 10 s)"
