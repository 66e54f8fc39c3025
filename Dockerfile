# imucald in a container: built in a Debian stage, run as a non-root user with the
# database on a volume. Build: docker build -t imucal .  Run:
#   docker run -v imucal-data:/var/lib/imucal -p 8080:8080 imucal
# (tests/container/smoke.sh builds and runs it, also on machines without registry).
FROM debian:bookworm-slim AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      cmake make g++ pkg-config libeigen3-dev nlohmann-json3-dev libcpp-httplib-dev \
      libssl-dev zlib1g-dev libsqlite3-dev libpq-dev libcairo2-dev libgeographiclib-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY core core
COPY domain domain
COPY http http
COPY server server
COPY cli cli
COPY migrations migrations
# The dashboard, embedded in imucald at build time (server/CMakeLists.txt).
COPY web web
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DIMUCAL_BUILD_TESTS=OFF \
      -DIMUCAL_BUILD_BENCH=OFF \
 && cmake --build build --parallel "$(nproc)" --target imucald imucal imucal-upload \
 && strip build/server/imucald build/cli/imucal build/cli/imucal-upload

FROM debian:bookworm-slim
ARG VERSION=0.2.0
ARG REVISION=unknown
ARG CREATED=unknown
LABEL org.opencontainers.image.title="imucal" \
      org.opencontainers.image.description="IMU calibration service: six-position, Allan, rate-table, multi-position and thermal runs per device, drift, lab records and certificates, and the parameters a device applies" \
      org.opencontainers.image.version="$VERSION" \
      org.opencontainers.image.revision="$REVISION" \
      org.opencontainers.image.created="$CREATED" \
      org.opencontainers.image.licenses="LicenseRef-imucal-proprietary" \
      org.opencontainers.image.vendor="imucal" \
      org.opencontainers.image.base.name="debian:bookworm-slim"
# The libraries the binaries load and nothing of their documentation.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libcpp-httplib0.11 libsqlite3-0 libpq5 libcairo2 fonts-dejavu-core \
 && rm -rf /var/lib/apt/lists/* /var/cache/debconf/*-old /var/log/* /usr/share/doc/* \
      /usr/share/man/* /usr/share/locale/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/imucal \
      --shell /usr/sbin/nologin imucal \
 && mkdir -p /var/lib/imucal && chown 10001:10001 /var/lib/imucal
COPY --from=build /src/build/server/imucald /src/build/cli/imucal /src/build/cli/imucal-upload \
     /usr/local/bin/
# Numeric, so that Kubernetes' runAsNonRoot can check it.
USER 10001:10001
VOLUME /var/lib/imucal
ENV IMUCAL_DB=/var/lib/imucal/imucal.db \
    IMUCAL_LISTEN=0.0.0.0:8080
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s CMD ["imucald", "healthcheck"]
ENTRYPOINT ["imucald"]
CMD ["serve"]
