# syntax=docker/dockerfile:1
# mantafsi service image: built on Debian 12, run on a slim Debian 12 with OSMesa (no GPU, no X).
# Each stage installs the packages deps/debian-packages.txt lists for it ("build" or "runtime"),
# the same list ./dev.sh setup reads, so the image and the developer set-up cannot drift.
#   docker build -f docker/Dockerfile -t mantafsi .        (from the repository root)
#   docker compose -f docker/compose.yaml up

ARG DEBIAN=debian:12-slim

FROM ${DEBIAN} AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
COPY deps/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^[[:space:]]*(#|$)/ && $2 ~ /(^|,)build(,|$)/ { print $1 }' /tmp/debian-packages.txt \
    | xargs env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake --preset release -DMANTAFSI_BUILD_TESTS=OFF -DMANTAFSI_BUILD_BENCH=OFF \
 && cmake --build --preset release --target mantafsi \
 && web-static/build.sh \
 && install -D -m 0755 build/release/server/mantafsi /out/usr/local/bin/mantafsi \
 && mkdir -p /out/usr/local/share/mantafsi \
 && if [ -d web-static ]; then cp -r web-static /out/usr/local/share/mantafsi/web-static; fi

FROM ${DEBIAN} AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
COPY deps/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^[[:space:]]*(#|$)/ && $2 ~ /(^|,)runtime(,|$)/ { print $1 }' /tmp/debian-packages.txt \
    | xargs env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/debian-packages.txt \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin mantafsi \
 && mkdir -p /data && chown mantafsi:mantafsi /data && chmod 0700 /data
COPY --from=build /out/ /
USER mantafsi
ENV MANTAFSI_DATA_DIR=/data
VOLUME ["/data"]
EXPOSE 8080
# SIGTERM drains: running jobs stop at their next step and return to the queue.
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/mantafsi"]
CMD ["serve", "--host", "0.0.0.0", "--port", "8080", "--data-dir", "/data"]
