#!/usr/bin/env bash
# How long a refused key takes, by what was wrong with it: a known key id with a
# wrong secret, against an unknown id (the same one again and again), 3000 each on
# one keep-alive connection to a fresh imucald on loopback; medians. The two
# should not tell apart whether an id exists. Given two binaries, both, in turn.
# Usage: bench/refusals.sh IMUCALD [IMUCALD ...]
set -euo pipefail
work=$(mktemp -d)
pid=
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
for imucald in "$@"; do
  rm -f "$work"/s.db*
  key=$("$imucald" keys add --db "$work/s.db" --scope read 2>/dev/null)
  "$imucald" serve --db "$work/s.db" --listen 127.0.0.1:18742 2>/dev/null &
  pid=$!
  for _ in $(seq 50); do curl -sf http://127.0.0.1:18742/readyz >/dev/null && break; sleep 0.1; done
  echo "$imucald:"
  /usr/bin/python3 - "$key" <<'PY'
import http.client, statistics, sys, time
key = sys.argv[1]
known_id = key.split("_")[1]
cases = {"known id, wrong secret": "imk_%s_%s" % (known_id, "0" * 64),
         "unknown id": "imk_%s_%s" % ("f" * 12, "0" * 64)}
conn = http.client.HTTPConnection("127.0.0.1", 18742)

def refusals(token, n):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        conn.request("GET", "/v1/devices", headers={"Authorization": "Bearer " + token})
        r = conn.getresponse()
        r.read()
        times.append(time.perf_counter() - t)
        assert r.status == 401, r.status
    return times

for token in cases.values():
    refusals(token, 500)  # warm
for name, token in cases.items():
    print("  %s: median %.1f us" % (name, statistics.median(refusals(token, 3000)) * 1e6))
PY
  kill "$pid"
  wait "$pid" 2>/dev/null || true
  pid=
done
