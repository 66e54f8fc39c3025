#!/usr/bin/env bash
# What a flood of unfinished heads makes imucald hold: CLIENTS processes each open
# CONNECTIONS connections to a fresh imucald on loopback and send 60 KB of a head
# they never finish (no key needed), hold them HOLD seconds, then leave. Prints
# imucald's peak RSS (VmHWM), its RSS while the flood holds, 10 s after the
# clients left, and how many connections were answered 503 (past the limit).
# Usage: bench/flood.sh [BUILD_DIR] [CLIENTS] [CONNECTIONS] [HOLD]
set -euo pipefail
build=${1:-build}
clients=${2:-2}
connections=${3:-9000}
hold=${4:-10}
work=$(mktemp -d)
port=18733
pid=
imucald="$build/server/imucald"
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
ulimit -n "$(ulimit -Hn)"  # imucald raises its own soft limit too
"$imucald" serve --db "$work/flood.db" --listen "127.0.0.1:$port" 2>/dev/null &
pid=$!
for _ in $(seq 50); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
rss() { awk -v f="$1:" '$1 == f { print $2 / 1024 " MB" }' "/proc/$pid/status"; }
echo "imucald at start: $(rss VmRSS)"
for c in $(seq "$clients"); do
  /usr/bin/python3 - "$port" "$connections" "$hold" >"$work/client$c" <<'PY' &
import resource, socket, sys, time
port, n, hold = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]
resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
head = b"GET /v1/fleet HTTP/1.1\r\nHost: x\r\n" + b"".join(
    b"X-Pad-%d: %s\r\n" % (i, b"p" * 5900) for i in range(10))  # 60 KB, never its empty line
socks, refused = [], 0
for _ in range(n):
    s = socket.create_connection(("127.0.0.1", port))
    s.setblocking(False)
    try:
        s.send(head)
    except OSError:
        pass
    socks.append(s)
time.sleep(hold / 2)
for s in socks:
    try:
        if s.recv(64).startswith(b"HTTP/1.1 503"):
            refused += 1
    except OSError:
        pass
time.sleep(hold / 2)
print(refused)
PY
done
sleep "$((hold * 3 / 4))"
echo "imucald while $clients × $connections connections hold: $(rss VmRSS)"
wait $(jobs -p | grep -v "^$pid$")
echo "answered 503: $(cat "$work"/client* | paste -sd+ | bc) of $((clients * connections))"
sleep 10
echo "imucald 10 s after the clients left: $(rss VmRSS) (peak $(rss VmHWM))"
