#!/usr/bin/env bash
# deploy/compose.yaml as an operator runs it: PostgreSQL, two imucald replicas and
# haproxy built and started; a key made in a replica, a run uploaded and looked up
# through the load balancer; one replica stopped, the lookup still answered by the
# other; a pg_dump as docs/operations.md shows it; everything torn down with its volume.
set -euo pipefail
cd "$(dirname "$0")/../.."
suite=bookworm
base="debian:${suite}-slim"
work=$(mktemp -d)
export IMUCAL_DB_PASSWORD=$(head -c 18 /dev/urandom | base64 | tr -d '/+=')
export IMUCAL_PORT=${IMUCAL_COMPOSE_PORT:-18490}
compose=(docker-compose -p "imucal-smoke-$$" -f deploy/compose.yaml)
cleanup() {
  "${compose[@]}" down -v --remove-orphans >/dev/null 2>&1 || true
  if declare -F stop_dockerd >/dev/null; then stop_dockerd; fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "compose smoke: FAILED: $*" >&2
  "${compose[@]}" logs --tail 20 >&2 || true
  exit 1
}

. tests/container/docker_ready.sh

start=$(date +%s)
"${compose[@]}" up -d --build --quiet-pull >"$work/up.log" 2>&1 || { cat "$work/up.log" >&2; fail "up"; }
lb="http://127.0.0.1:$IMUCAL_PORT"
for _ in $(seq 150); do curl -sf "$lb/readyz" >/dev/null && break; sleep 0.2; done
curl -sf "$lb/readyz" >/dev/null || fail "not ready through haproxy"
echo "compose smoke: up and ready in $(( $(date +%s) - start )) s"

key=$("${compose[@]}" exec -T imucald-a sh -c 'imucald keys add --db "$IMUCAL_DB" --scope admin' 2>/dev/null)
"${compose[@]}" exec -T imucald-b sh -c \
  "imucal simulate --out /tmp/run --seed 5 --seconds 10 >/dev/null && \
   IMUCAL_KEY=$key imucal upload --server http://haproxy:8080 /tmp/run/*.txt" | grep -q "stored run" \
  || fail "upload through haproxy"
lookup() {
  curl -sf -H "Authorization: Bearer $key" "$lb/v1/devices/SIM00001/calibration"
}
first=$(lookup) || fail "lookup"
# Outputs are taken whole, then searched: grep -q on a pipe may end the writer by
# SIGPIPE, which pipefail counts as the pipeline's failure.
logs=$("${compose[@]}" logs imucald-a imucald-b)
grep -q '"password"' <<<"$logs" && fail "a log line names a password"
grep -qF "$IMUCAL_DB_PASSWORD" <<<"$logs" && fail "a log line holds the password"
dump=$("${compose[@]}" exec -T postgres pg_dump -U postgres imucal) || fail "pg_dump in the postgres container"
grep -q "CREATE TABLE public.runs" <<<"$dump" || fail "the dump has no runs table"
"${compose[@]}" stop -t 10 imucald-a >/dev/null 2>&1
for _ in $(seq 10); do
  [ "$(lookup)" = "$first" ] || fail "a lookup failed with one replica stopped"
done
echo "compose smoke: passed (build, up, key, upload and lookup through haproxy, one replica stopped)"
