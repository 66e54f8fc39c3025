# imucal beyond one machine: PostgreSQL, two imucald replicas over it, and haproxy
# in front on 127.0.0.1:8080 (deploy/haproxy/haproxy.cfg). docs/operations.md,
# "Several replicas on PostgreSQL", has the commands; in short, from the repository root:
#   export IMUCAL_DB_PASSWORD=$(head -c 18 /dev/urandom | base64)
#   docker-compose -f deploy/compose.yaml up -d --build
# Every image is built here from Debian's packages: no registry is needed beyond
# debian:bookworm-slim (tests/container/smoke.sh makes it where none answers).
version: "3.8"

x-imucald: &imucald
  image: imucal:latest
  build:
    context: ..
    dockerfile: Dockerfile
    network: host  # apt inside the build; works with or without a default bridge
  environment:
    # The password comes from PGPASSWORD, never from the URI: imucald logs the URI.
    IMUCAL_DB: postgresql://imucal@postgres:5432/imucal
    PGPASSWORD: ${IMUCAL_DB_PASSWORD:?set IMUCAL_DB_PASSWORD}
    IMUCAL_LISTEN: 0.0.0.0:8080
    IMUCAL_DB_POOL: "8"
  depends_on:
    postgres:
      condition: service_healthy
  restart: unless-stopped
  stop_grace_period: 30s

services:
  postgres:
    image: imucal-postgres:15
    build:
      context: ./postgres
      network: host
    environment:
      POSTGRES_PASSWORD: ${IMUCAL_DB_PASSWORD:?set IMUCAL_DB_PASSWORD}
    volumes:
      - postgres-data:/var/lib/postgresql/data
    restart: unless-stopped
    stop_grace_period: 60s

  imucald-a: *imucald
  imucald-b: *imucald

  haproxy:
    image: imucal-haproxy:2.6
    build:
      context: ./haproxy
      network: host
    environment:
      IMUCALD_A: imucald-a:8080
      IMUCALD_B: imucald-b:8080
    ports:
      - "127.0.0.1:${IMUCAL_PORT:-8080}:8080"
    depends_on:
      - imucald-a
      - imucald-b
    restart: unless-stopped

volumes:
  postgres-data:
