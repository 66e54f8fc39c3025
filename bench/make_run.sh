#!/usr/bin/env bash
# Seconds from `make run` in a fresh clone of COMMIT (default HEAD) to imucald's
# first answer, the newcomer's first wait (issue 27's target: under 200 s on 2
# cores). The clone is made in a temporary folder and removed after; the
# packages must be installed already (they are not counted).
# Usage: bench/make_run.sh [COMMIT]
set -euo pipefail
cd "$(dirname "$0")/.."
commit=${1:-HEAD}
work=$(mktemp -d)
trap 'kill "$run" 2>/dev/null || true; pkill -f "imucald serve --db var/imucal.db --listen 127.0.0.1:$port" || true; rm -rf "$work"' EXIT
git clone -q --no-checkout . "$work/imucal"
git -C "$work/imucal" checkout -q "$commit"
[ -e ../shared ] && ln -s "$(cd ../shared && pwd)" "$work/shared"
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
start=$(date +%s.%N)
if grep -q '^LISTEN ?=' "$work/imucal/Makefile"; then
  (cd "$work/imucal" && exec make run LISTEN="127.0.0.1:$port") >"$work/run.log" 2>&1 &
else  # before make run took LISTEN: the same command with the port in its place
  sed -i "s/127\.0\.0\.1:8080/127.0.0.1:$port/g" "$work/imucal/Makefile"
  (cd "$work/imucal" && exec make run) >"$work/run.log" 2>&1 &
fi
run=$!
until curl -sf "http://127.0.0.1:$port/readyz" >/dev/null; do
  kill -0 "$run" 2>/dev/null || { tail -20 "$work/run.log"; exit 1; }
  sleep 0.5
done
end=$(date +%s.%N)
echo "make run, fresh clone of $(git rev-parse --short "$commit"), $(nproc) cores: first answer after $(echo "$end - $start" | bc) s"
