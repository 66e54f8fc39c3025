# haproxy from Debian's package with deploy/haproxy/haproxy.cfg (the configuration
# the fleet tests run), as a non-root user.
FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends haproxy \
 && rm -rf /var/lib/apt/lists/* /usr/share/doc/* /usr/share/man/*
COPY haproxy.cfg /etc/haproxy/haproxy.cfg
USER haproxy
ENV IMUCAL_LB_LISTEN=0.0.0.0:8080
EXPOSE 8080
# SIGUSR1 lets requests in flight finish; SIGTERM would cut them.
STOPSIGNAL SIGUSR1
ENTRYPOINT ["haproxy", "-db", "-f", "/etc/haproxy/haproxy.cfg"]
