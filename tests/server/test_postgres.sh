#!/usr/bin/env bash
# A PostgreSQL server for the tests: Debian's postgresql-15 (initdb, pg_ctl) in the
# directory DIR (which the user postgres must be able to enter), on a free loopback
# port, with a role `imucal` that logs in with a password (scram-sha-256) and may
# create databases. `start DIR` writes
# DIR/uri, the server's base URI (postgresql://imucal:PASSWORD@127.0.0.1:PORT), which
# the tests read (IMUCAL_TEST_POSTGRES=DIR/uri); `crash DIR` stops it as a crash
# would (immediate mode: no checkpoint, every backend killed), `resume DIR` starts it
# again on the same port; `stop DIR` stops it and removes DIR.
# As root, the server runs as the user postgres (initdb refuses root).
set -euo pipefail
command=${1:?start, crash, resume or stop}
dir=$(realpath -m "${2:?a directory}")
bin=${IMUCAL_PG_BIN:-$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)}
[ -x "$bin/initdb" ] || { echo "no PostgreSQL server binaries (apt-get install postgresql-15)" >&2; exit 1; }
as_owner() {
  if [ "$(id -u)" = 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}
case "$command" in
  start)
    as_owner "$bin/pg_ctl" -D "$dir/data" -m immediate stop >/dev/null 2>&1 || true
    rm -rf "$dir"
    mkdir -p "$dir"
    [ "$(id -u)" = 0 ] && chown postgres: "$dir"
    port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    password=$(head -c 18 /dev/urandom | base64 | tr -d '/+=')
    as_owner "$bin/initdb" -D "$dir/data" -U postgres --auth-local=trust --auth-host=scram-sha-256 \
      >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    # fsync off: a test server's data need not survive a power cut, only a crash
    # of its processes (commits are written to the WAL before they are answered).
    echo "-p $port -c listen_addresses=127.0.0.1 -c unix_socket_directories=$dir -c fsync=off \
-c max_connections=300" >"$dir/options"
    as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 30 start -o "$(cat "$dir/options")" \
      >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
    as_owner "$bin/psql" -h "$dir" -p "$port" -U postgres -d postgres -q -v ON_ERROR_STOP=1 \
      -c "CREATE ROLE imucal LOGIN CREATEDB PASSWORD '$password'" >/dev/null
    echo "postgresql://imucal:$password@127.0.0.1:$port" >"$dir/uri"
    chmod 644 "$dir/uri"
    echo "PostgreSQL on 127.0.0.1:$port ($dir)"
    ;;
  crash)
    as_owner "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null
    ;;
  resume)
    as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 30 start -o "$(cat "$dir/options")" \
      >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
    ;;
  stop)
    as_owner "$bin/pg_ctl" -D "$dir/data" -m fast -w stop >/dev/null 2>&1 || true
    rm -rf "$dir"
    ;;
  *) echo "usage: test_postgres.sh start|crash|resume|stop DIR" >&2; exit 2 ;;
esac
