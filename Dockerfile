# spinaxis service image: `spinaxis serve` on 0.0.0.0:8080, database on the /data volume.
#   docker build -t spinaxis .
#   docker run -p 8080:8080 -v spinaxis-data:/data spinaxis
#   docker run --rm -v spinaxis-data:/data spinaxis token create --name ops --role operator

# ---- build: the release binary (SQLite is compiled in by sqlx's bundled libsqlite3)
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY . .
# static/ (the dashboard) is optional for the API; make sure the runtime COPY finds it.
RUN mkdir -p static && cargo build --release --locked --bin spinaxis

# ---- runtime: a small Debian with curl for the health check, a non-root user
FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /app --shell /usr/sbin/nologin spinaxis \
    && mkdir -p /app /data \
    && chown spinaxis:spinaxis /data
COPY --from=build /src/target/release/spinaxis /usr/local/bin/spinaxis
COPY --from=build /src/static /app/static
WORKDIR /app
ENV SPINAXIS_DB=/data/spinaxis.db \
    SPINAXIS_BIND=0.0.0.0:8080 \
    SPINAXIS_STATIC_DIR=/app/static \
    SPINAXIS_PRODUCTS_DIR=/data/products \
    SPINAXIS_LOG_FORMAT=json \
    RUST_LOG=info
VOLUME ["/data"]
EXPOSE 8080
USER spinaxis
# The port of SPINAXIS_BIND (whatever its host part), so a changed port stays healthy.
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS "http://127.0.0.1:${SPINAXIS_BIND##*:}/health" || exit 1
ENTRYPOINT ["spinaxis"]
CMD ["serve"]
