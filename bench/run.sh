#!/usr/bin/env bash
# Benchmarks of issue 2, on this machine, in one run:
#  1. parse_bench (Google Benchmark): Xsens export parsing, target >= 400 MB/s on one core;
#  2. `imucal calibrate` on five simulated 60 s, 100 Hz six-position runs, whole
#     process, against the pandas port of the seed's Appendix C script on the same
#     files: target >= 30 times faster; peak memory of imucal, target < 64 MB.
#  3. `imucal thermal` on a one-hour, 100 Hz warm-up, whole process: target < 1 s;
#  4. the service on loopback: median time of one six-position upload (six 60 s,
#     100 Hz files) end to end, and of one calibration lookup (bench/service_latency).
# Usage: bench/run.sh [BUILD_DIR]   (needs python3-pandas, python3-scipy, time, hyperfine)
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
imucal="$build/cli/imucal"
python=/usr/bin/python3   # Debian's, which has python3-pandas
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== parse_bench"
"$build/bench/parse_bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  | grep -E "median|Benchmark"

echo "== five simulated runs (60 s, 100 Hz, space-delimited, 12-line header)"
for r in 1 2 3 4 5; do
  "$imucal" simulate --out "$work/runs" --seed "$r" --seconds 60 --rate-hz 100 \
    --delimiter space --names seed --prefix "run${r}_" >/dev/null
done
mv "$work"/runs/*truth.json "$work"/
du -sh "$work/runs" | awk '{print "data: " $1 " in 30 files"}'

files() { ls "$work"/runs/run"$1"_*.txt | tr '\n' ' '; }
imucal_cmd="for r in 1 2 3 4 5; do $imucal calibrate $work/runs/run\${r}_*.txt >/dev/null; done"
python_cmd="$python $here/seed_appendix_c.py $work/runs"
hyperfine --style basic --warmup 2 --runs 20 --export-json "$work/imucal.json" "$imucal_cmd" >/dev/null
hyperfine --style basic --warmup 1 --runs 5 --export-json "$work/python.json" "$python_cmd" >/dev/null
mean_s() { "$python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["results"][0]["median"])' "$1"; }
imucal_s=$(mean_s "$work/imucal.json")
python_s=$(mean_s "$work/python.json")
peak_kb=0
for r in 1 2 3 4 5; do
  kb=$(/usr/bin/time -f %M "$imucal" calibrate $(files $r) 2>&1 >/dev/null | tail -1)
  (( kb > peak_kb )) && peak_kb=$kb
done

echo "== whole process, five runs (hyperfine medians: 20 runs of imucal x5, 5 of python)"
awk -v i="$imucal_s" -v p="$python_s" -v kb="$peak_kb" 'BEGIN {
  printf "imucal calibrate x5:      %8.1f ms\n", i * 1000
  printf "seed script (pandas):     %8.1f ms\n", p * 1000
  printf "speed-up:                 %8.1f x   (target >= 30)\n", p / i
  printf "imucal peak RSS:          %8.1f MB  (target < 64)\n", kb / 1024
}'

echo "== thermal: one-hour, 100 Hz warm-up (hyperfine median of 10, whole process)"
"$imucal" simulate --kind thermal --out "$work/thermal" --seconds 3600 --rate-hz 100 >/dev/null
du -h "$work/thermal/warmup.txt" | awk '{print "data: " $1}'
hyperfine --style basic --warmup 1 --runs 10 --export-json "$work/thermal.json" \
  "$imucal thermal $work/thermal/warmup.txt" >/dev/null
awk -v t="$(mean_s "$work/thermal.json")" 'BEGIN { printf "imucal thermal:           %8.1f ms  (target < 1000)\n", t * 1000 }'

echo "== service on loopback"
"$build/server/imucald" keys add --db "$work/service.db" --scope write >"$work/key" 2>/dev/null
"$build/server/imucald" serve --db "$work/service.db" --listen 127.0.0.1:0 2>"$work/server.log" &
server_pid=$!
trap 'kill $server_pid 2>/dev/null; rm -rf "$work"' EXIT
for i in $(seq 100); do
  port=$(grep -o 'http://127.0.0.1:[0-9]*' "$work/server.log" | grep -o '[0-9]*$' || true)
  [ -n "$port" ] && break
  sleep 0.05
done
"$build/bench/service_latency" --server "http://127.0.0.1:$port" --key "$(cat "$work/key")"
