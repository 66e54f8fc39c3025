#!/usr/bin/env bash
# GET .../runs/{id}/samples?file= of one long recording, four requests at once: a
# static Xsens export of SECONDS at 100 Hz (22000 s: about 350 MB), uploaded as an
# Allan run to a fresh imucald on loopback, which is then started again (so that
# its peak RSS, VmHWM, is the requests' alone). Prints each request's time and
# imucald's RSS before, at its peak and after.
# Usage: bench/samples.sh [BUILD_DIR] [SECONDS]
set -euo pipefail
build=${1:-build}
seconds=${2:-22000}
work=$(mktemp -d)
port=18735
pid=
imucald="$build/server/imucald"
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
"$build/cli/imucal" simulate --kind allan --out "$work" --seconds "$seconds" --rate-hz 100 \
  --device-id 03700001 >/dev/null
du -h "$work/static.txt" | awk '{print "recording: " $1}'
key=$("$imucald" keys add --db "$work/s.db" --scope write 2>/dev/null)
serve() {
  "$imucald" serve --db "$work/s.db" --listen "127.0.0.1:$port" --max-upload-mb 1024 2>/dev/null &
  pid=$!
  for _ in $(seq 50); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
}
serve
rss() { awk -v f="$1:" '$1 == f { print $2 / 1024 " MB" }' "/proc/$pid/status"; }
IMUCAL_KEY=$key "$build/cli/imucal" upload --server "http://127.0.0.1:$port" --kind allan \
  "$work/static.txt" >"$work/upload.txt"
run=$(sed -n 's/^stored run \([0-9]*\) .*/\1/p' "$work/upload.txt")
kill "$pid"
wait "$pid" || true
serve
echo "imucald started again: $(rss VmRSS)"
for n in 1 2 3 4; do
  curl -s -o /dev/null -H "Authorization: Bearer $key" \
    -w "  samples $n: %{time_total} s, HTTP %{http_code}, %{size_download} bytes\n" \
    "http://127.0.0.1:$port/v1/devices/03700001/runs/$run/samples?file=static.txt" &
done
wait $(jobs -p | grep -v "^$pid$")
echo "imucald after four samples requests at once: $(rss VmRSS) (peak $(rss VmHWM))"
