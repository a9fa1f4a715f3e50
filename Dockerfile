# gyrocast: multi-stage build. The runtime image holds only the binary and
# runs as an unprivileged user; the database lives on a volume.
#
#   docker build -t gyrocast .
#   docker run -p 8080:8080 -v gyrocast-data:/data gyrocast

FROM rust:1.95-bookworm AS build
WORKDIR /src
# Dependencies first, so edits to the sources reuse the cached layer.
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches && echo 'fn main() {}' > src/main.rs && touch src/lib.rs \
    && echo 'fn main() {}' > benches/fleet.rs \
    && cargo build --release --locked || true
COPY . .
RUN touch src/main.rs src/lib.rs && cargo build --release --locked --bin gyrocast

FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin gyrocast \
    && mkdir -p /data && chown gyrocast /data
COPY --from=build /src/target/release/gyrocast /usr/local/bin/gyrocast
USER gyrocast
WORKDIR /data
VOLUME ["/data"]
# Beyond loopback gyrocast requires an API key and will not start without
# one. Make the first key on the volume before the first start:
#   docker run --rm -v gyrocast-data:/data IMAGE keys create --role admin
ENV GYROCAST_ADDR=0.0.0.0:8080 \
    GYROCAST_DB=sqlite:///data/gyrocast.db
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["gyrocast"]
CMD ["serve"]
