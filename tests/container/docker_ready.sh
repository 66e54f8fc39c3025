# Sourced by the container tests: a Docker daemon that answers (started as root
# the way ../shared/notes/container.md describes, no bridge or iptables, when none
# does; the caller's cleanup calls stop_dockerd), docker-compose, curl, and the base
# image $base (pulled, or made from Debian's packages with debootstrap in $work).
# Needs: suite, base, work, and a fail function.

# Stops the daemon started here, if any, and waits until it has exited: a test run
# right after (.ci/run runs two) must not meet its pid file.
stop_dockerd() {
  [ -n "${dockerd_pid:-}" ] || return 0
  kill "$dockerd_pid" 2>/dev/null || return 0
  for _ in $(seq 60); do kill -0 "$dockerd_pid" 2>/dev/null || return 0; sleep 0.5; done
  kill -9 "$dockerd_pid" 2>/dev/null || true
  rm -f /tmp/dockerd/pid
}
if ! command -v dockerd >/dev/null || ! command -v docker-compose >/dev/null || ! command -v curl >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq docker.io docker-compose debootstrap curl
fi
if ! docker info >/dev/null 2>&1; then
  mkdir -p /tmp/dockerd
  dockerd --data-root /tmp/dockerd/root --exec-root /tmp/dockerd/exec --pidfile /tmp/dockerd/pid \
    --iptables=false --bridge=none >/tmp/dockerd/log 2>&1 &
  dockerd_pid=$!
  for _ in $(seq 60); do docker info >/dev/null 2>&1 && break; sleep 1; done
  docker info >/dev/null 2>&1 || fail "dockerd did not start: $(tail -5 /tmp/dockerd/log)"
fi
if ! docker image inspect "$base" >/dev/null 2>&1 && ! docker pull -q "$base" >/dev/null 2>&1; then
  command -v debootstrap >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap
  echo "smoke: making $base with debootstrap"
  debootstrap --variant=minbase "$suite" "$work/rootfs" >"$work/debootstrap.log" 2>&1 \
    || fail "debootstrap: $(tail -5 "$work/debootstrap.log")"
  tar -C "$work/rootfs" -c . | docker import - "$base" >/dev/null
fi

