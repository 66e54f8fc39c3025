# PostgreSQL 15 from Debian's package, for deploy/compose.yaml where no registry
# serves the official image (which works the same: POSTGRES_PASSWORD, a volume).
FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends postgresql-15 \
 && rm -rf /var/lib/apt/lists/* /usr/share/doc/* /usr/share/man/* \
 && mkdir -p /var/lib/postgresql/data /run/postgresql \
 && chown postgres:postgres /var/lib/postgresql/data /run/postgresql
COPY entrypoint.sh /usr/local/bin/imucal-postgres
ENV PATH=/usr/lib/postgresql/15/bin:$PATH PGDATA=/var/lib/postgresql/data
USER postgres
VOLUME /var/lib/postgresql/data
EXPOSE 5432
HEALTHCHECK --interval=2s --timeout=3s --start-period=30s CMD ["pg_isready", "-q", "-h", "127.0.0.1"]
# SIGINT: a fast shutdown (connections closed, a checkpoint), not a crash.
STOPSIGNAL SIGINT
ENTRYPOINT ["imucal-postgres"]
