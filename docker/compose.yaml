# docker compose -f docker/compose.yaml up --build
# API keys: BREAKLINE_API_KEYS=key-one-12345,key-two-67890 docker compose -f docker/compose.yaml up
name: breakline

services:
  api:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: breakline:latest
    # add "--demo" to load the demo valley into an empty volume
    command: ["breakline", "serve", "--host", "0.0.0.0", "--port", "8000", "--data-dir", "/data", "--no-access-log"]
    ports:
      - "${BREAKLINE_PORT:-8000}:8000"
    volumes:
      - breakline-data:/data
    environment:
      # comma-separated; empty: no authentication (do not expose such a server)
      BREAKLINE_API_KEYS: "${BREAKLINE_API_KEYS:-}"
      BREAKLINE_CORS_ORIGINS: "${BREAKLINE_CORS_ORIGINS:-}"
      BREAKLINE_MAX_BODY_BYTES: "${BREAKLINE_MAX_BODY_BYTES:-67108864}"
      BREAKLINE_MAX_SURFACE_POINTS: "${BREAKLINE_MAX_SURFACE_POINTS:-2000000}"
      BREAKLINE_MAX_ELEVATION_POINTS: "${BREAKLINE_MAX_ELEVATION_POINTS:-1000000}"
      BREAKLINE_MAX_RASTER_CELLS: "${BREAKLINE_MAX_RASTER_CELLS:-100000000}"
      BREAKLINE_CACHE_BYTES: "${BREAKLINE_CACHE_BYTES:-536870912}"
      BREAKLINE_JOB_WORKERS: "${BREAKLINE_JOB_WORKERS:-2}"
      BREAKLINE_MAX_QUEUED_JOBS: "${BREAKLINE_MAX_QUEUED_JOBS:-100}"
      BREAKLINE_SYNC_BUILD_MAX_POINTS: "${BREAKLINE_SYNC_BUILD_MAX_POINTS:-200000}"
    restart: unless-stopped
    stop_grace_period: 20s

volumes:
  breakline-data:
