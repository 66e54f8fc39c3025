#!/usr/bin/env bash
# GET /v1/fleet, what the dashboard's device list reads, for a fleet of 1000 devices
# with two six-position runs each (uploaded as pose summaries to a fresh imucald on
# loopback): the first answer (composed from the store) and the next ones (kept
# while the store does not change), whole request with curl, as a browser asks
# (Accept-Encoding: gzip, deflate, br); the first after imucald is restarted.
# Then, after one more upload (a change), four dashboards loading it at once, and
# four filtered lists that match nothing (?status=failed&limit=100) at once;
# imucald's RSS after each.
# Usage: bench/fleet.sh [BUILD_DIR] [DEVICES]
set -euo pipefail
build=${1:-build}
devices=${2:-1000}
work=$(mktemp -d)
port=18731
imucald="$build/server/imucald"
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
key=$("$imucald" keys add --db "$work/fleet.db" --scope write 2>/dev/null)
"$imucald" serve --db "$work/fleet.db" --listen "127.0.0.1:$port" 2>"$work/log" &
pid=$!
for _ in $(seq 50); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
/usr/bin/python3 - "$key" "$port" "$devices" <<'PY'
import json, random, sys, urllib.request
key, port, devices = sys.argv[1], sys.argv[2], int(sys.argv[3])
for i in range(devices):
    for r in range(2):
        rnd = random.Random(2 * i + r)
        poses = []
        for axis in range(3):
            for sign in (1, -1):
                a = [rnd.gauss(0, 0.02) for _ in range(3)]
                a[axis] += sign * 9.8127
                poses.append({"accel_mean": a, "gyro_mean": [rnd.gauss(0, 1e-3) for _ in range(3)],
                              "accel_std": [0.006] * 3, "gyro_std": [0.0017] * 3, "samples": 2000})
        body = json.dumps({"positions": poses, "recorded_at": "2026-0%d-01T00:00:00Z" % (1 + r)}).encode()
        req = urllib.request.Request("http://127.0.0.1:%s/v1/devices/FLEET%04d/runs" % (port, i), data=body,
                                     headers={"Authorization": "Bearer " + key, "Content-Type": "application/json"})
        urllib.request.urlopen(req).read()
PY
rss() { awk '$1 == "VmRSS:" { print $2 / 1024 " MB" }' "/proc/$pid/status"; }
echo "imucald after the uploads: $(rss); $(curl -s "http://127.0.0.1:$port/metrics" | grep "^imucal_fleet_reads_total")"
echo "fleet of $devices devices, 2 runs each: GET /v1/fleet"
for n in 1 2 3 4 5; do
  curl -s -o /dev/null -H "Authorization: Bearer $key" -H "Accept-Encoding: gzip, deflate, br" \
    -w "  request $n: %{time_total} s, %{size_download} bytes (gzip)\n" "http://127.0.0.1:$port/v1/fleet"
done
kill "$pid"; wait "$pid" 2>/dev/null || true
"$imucald" serve --db "$work/fleet.db" --listen "127.0.0.1:$port" 2>>"$work/log" &
pid=$!
for _ in $(seq 50); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
curl -s -o /dev/null -H "Authorization: Bearer $key" -H "Accept-Encoding: gzip, deflate, br" \
  -w "  the first after a restart: %{time_total} s\n" "http://127.0.0.1:$port/v1/fleet"
change() {  # one more device: the store's version moves on
  /usr/bin/python3 - "$key" "$port" "$1" <<'PY'
import json, sys, urllib.request
key, port, serial = sys.argv[1:]
poses = []
for axis in range(3):
    for sign in (1, -1):
        a = [0.01, -0.02, 0.03]
        a[axis] = sign * 9.8127
        poses.append({"accel_mean": a, "gyro_mean": [1e-3, -2e-3, 5e-4], "accel_std": [0.006] * 3,
                      "gyro_std": [0.0017] * 3, "samples": 2000})
req = urllib.request.Request("http://127.0.0.1:%s/v1/devices/%s/runs" % (port, serial),
                             data=json.dumps({"positions": poses}).encode(),
                             headers={"Authorization": "Bearer " + key, "Content-Type": "application/json"})
urllib.request.urlopen(req).read()
PY
}
together() {
  local what=$1 path=$2
  for n in 1 2 3 4; do
    curl -s -o /dev/null -H "Authorization: Bearer $key" -H "Accept-Encoding: gzip, deflate, br" \
      -w "  $what $n: %{time_total} s, HTTP %{http_code}\n" "http://127.0.0.1:$port$path" &
  done
  wait $(jobs -p | grep -v "^$pid$")
}
change CHANGE1
echo "after a change, four GET /v1/fleet at once:"
together fleet /v1/fleet
echo "imucald: $(rss); $(curl -s "http://127.0.0.1:$port/metrics" | grep "^imucal_fleet_reads_total")"
change CHANGE2
echo "after a change, four GET /v1/devices?status=failed&limit=100 at once:"
together list "/v1/devices?status=failed&limit=100"
echo "then four more at the same version:"
together list "/v1/devices?status=failed&limit=100"
echo "imucald: $(rss); $(curl -s "http://127.0.0.1:$port/metrics" | grep '^imucal_fleet_reads_total')"
sleep 12  # imucald returns the heap's free pages to the system every 10 s
echo "imucald 12 s later: $(rss)"
