#!/usr/bin/env bash
# Container smoke test: builds the image, runs it on a volume, makes a key, uploads
# a simulated run, looks it up, checks the health check, stops the container
# (SIGTERM), and finds the data again in a new container on the same volume.
#
# Where no Docker daemon answers, it starts one, as root, the way
# ../shared/notes/container.md describes (no bridge, no iptables); where the base
# image cannot be pulled, it makes it from Debian's packages with debootstrap. The
# Dockerfile is the same either way.
set -euo pipefail
cd "$(dirname "$0")/../.."
suite=bookworm
base="debian:${suite}-slim"
image=imucal:smoke
port=${IMUCAL_SMOKE_PORT:-18480}
work=$(mktemp -d)
volume="imucal-smoke-$$"
containers=()
cleanup() {
  for c in "${containers[@]}"; do docker rm -f "$c" >/dev/null 2>&1 || true; done
  docker volume rm "$volume" >/dev/null 2>&1 || true
  if declare -F stop_dockerd >/dev/null; then stop_dockerd; fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "smoke: FAILED: $*" >&2; exit 1; }

. tests/container/docker_ready.sh

start=$(date +%s)
docker build --network host -q -t "$image" . >/dev/null || fail "docker build"
echo "smoke: image built in $(( $(date +%s) - start )) s"

run() {  # starts a container on the volume; prints its id
  docker run -d --network host --health-interval 1s -v "$volume:/var/lib/imucal" \
    -e IMUCAL_LISTEN="127.0.0.1:$port" "$image"
}
wait_ready() {
  for _ in $(seq 50); do
    curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && return 0
    sleep 0.2
  done
  fail "the server did not become ready: $(docker logs "$1" 2>&1 | tail -5)"
}

c1=$(run); containers+=("$c1")
wait_ready "$c1"
[ "$(docker exec "$c1" id -u)" != 0 ] || fail "the server runs as root"
[ "$(docker inspect -f '{{.Config.User}}' "$image")" = 10001:10001 ] || fail "USER is not numeric"
[ "$(docker inspect -f '{{index .Config.Labels "org.opencontainers.image.title"}}' "$image")" = imucal ] \
  || fail "no OCI labels"
echo "smoke: image $(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.1f MB", $1 / 1e6}')"
docker logs "$c1" 2>&1 | while read -r line; do
  echo "$line" | python3 -c 'import json, sys; json.loads(sys.stdin.read())' 2>/dev/null \
    || fail "a log line is not JSON: $line"
done
key=$(docker exec "$c1" imucald keys add --db /var/lib/imucal/imucal.db --scope admin 2>/dev/null)
docker exec "$c1" imucal simulate --out /tmp/run --seed 7 --seconds 20 >/dev/null
docker exec -e IMUCAL_KEY="$key" "$c1" sh -c \
  "imucal upload --server http://127.0.0.1:$port /tmp/run/*.txt" | grep -q "stored run 1" \
  || fail "upload"
lookup() {
  curl -sf -H "Authorization: Bearer $key" "http://127.0.0.1:$port/v1/devices/SIM00001/calibration"
}
first=$(lookup) || fail "lookup"
echo "$first" | grep -q '"run_id":"1"' || fail "lookup served $first"
# The certificate of the released run, drawn with the image's own cairo and fonts.
curl -sf -X POST -H "Authorization: Bearer $key" \
  "http://127.0.0.1:$port/v1/devices/SIM00001/runs/1/release" >/dev/null || fail "release"
curl -sf -H "Authorization: Bearer $key" -o "$work/certificate.pdf" \
  "http://127.0.0.1:$port/v1/devices/SIM00001/runs/1/certificate" || fail "certificate"
[ "$(head -c 5 "$work/certificate.pdf")" = "%PDF-" ] || fail "the certificate is not a PDF"
first=$(lookup) || fail "lookup after the release"
# The dashboard the image carries: its page, its script, and the device list it
# asks the API for once a key is entered.
curl -sf "http://127.0.0.1:$port/" | grep -q "<title>imucal</title>" || fail "no dashboard at /"
curl -sf "http://127.0.0.1:$port/web/app.js" | grep -q "/v1/fleet" || fail "no dashboard script"
curl -sf -H "Authorization: Bearer $key" "http://127.0.0.1:$port/v1/fleet" | grep -q '"SIM00001"' \
  || fail "the dashboard's device list"
for _ in $(seq 20); do
  [ "$(docker inspect -f '{{.State.Health.Status}}' "$c1")" = healthy ] && break
  sleep 0.5
done
[ "$(docker inspect -f '{{.State.Health.Status}}' "$c1")" = healthy ] || fail "not healthy"

start_ns=$(date +%s%N)
docker stop -t 10 "$c1" >/dev/null
stop_ms=$(( ($(date +%s%N) - start_ns) / 1000000 ))
code=$(docker inspect -f '{{.State.ExitCode}}' "$c1")
[ "$code" = 0 ] || fail "exit code $code after SIGTERM"
echo "smoke: stopped on SIGTERM in $stop_ms ms, exit code 0"

c2=$(run); containers+=("$c2")
wait_ready "$c2"
[ "$(lookup)" = "$first" ] || fail "the data did not survive a restart on the volume"
echo "smoke: passed (build, non-root run, key, upload, lookup, certificate, dashboard, health, SIGTERM, restart)"
