#!/usr/bin/env bash
# Allan analysis of a 3-hour, 100 Hz, six-channel static recording (a simulated
# Xsens export, about 170 MB), parsing included, whole process: `imucal allan
# --json` (issue 17's targets: at most 0.3 s, peak memory under 64 MB) against
# bench/allan_numpy.py, the same overlapping statistic vectorised with numpy, on
# the same file in the same run. Also checks that both give the same curve.
# Usage: bench/allan.sh [BUILD_DIR]   (needs python3-numpy, python3-pandas, hyperfine, time)
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
python=/usr/bin/python3   # Debian's, which has python3-numpy and python3-pandas
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$build/cli/imucal" simulate --kind allan --out "$work" --seconds 10800 --rate-hz 100 \
  --gyro-n 1e-4 --gyro-b 2e-5 --gyro-k 1e-6 >/dev/null
file="$work/static.txt"
du -h "$file" | awk '{print "data: " $1 ", 1080000 samples x 6 channels"}'

"$build/cli/imucal" allan --json "$file" >"$work/imucal_out.json"
"$python" "$here/allan_numpy.py" "$file" >"$work/numpy_out.json"
"$python" - "$work/imucal_out.json" "$work/numpy_out.json" <<'PY'
import json, sys
ours = json.load(open(sys.argv[1]))["channels"]
theirs = json.load(open(sys.argv[2]))
worst = max(abs(d / p["deviation"] - 1)
            for c in theirs for (t, d), p in zip(theirs[c], ours[c]["points"]))
assert all(len(theirs[c]) == len(ours[c]["points"]) for c in theirs)
print(f"same curve: {len(theirs['Gyr_X'])} points per channel, largest relative difference {worst:.1e}")
PY

peak_kb=$(/usr/bin/time -f %M "$build/cli/imucal" allan --json "$file" 2>&1 >/dev/null | tail -1)
hyperfine --style basic --warmup 1 --runs 10 --export-json "$work/imucal.json" \
  "$build/cli/imucal allan --json $file" >/dev/null
hyperfine --style basic --warmup 1 --runs 5 --export-json "$work/numpy.json" \
  "$python $here/allan_numpy.py $file" >/dev/null
median() { "$python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["results"][0]["median"])' "$1"; }
awk -v i="$(median "$work/imucal.json")" -v p="$(median "$work/numpy.json")" -v kb="$peak_kb" 'BEGIN {
  printf "imucal allan:         %7.3f s  (target <= 0.3 s)\n", i
  printf "imucal peak memory:   %7.1f MB (target < 64 MB)\n", kb / 1024
  printf "numpy (cumsum):       %7.3f s\n", p
  printf "imucal is %.1f x as fast (target >= 1)\n", p / i
}'
