# syntax=docker/dockerfile:1
# Breakline HTTP API image. Build from the repository root:
#
#   docker build -f docker/Dockerfile -t breakline .
#   docker run -p 8000:8000 -v breakline-data:/data breakline
#
# Stage 1 compiles the C++ core and builds the wheel; stage 2 is a slim
# Python runtime with only the wheel (and its PyPI dependencies) installed,
# running as a non-root user. docker/smoke.sh does the same steps without
# Docker (wheel -> fresh venv -> serve -> /healthz).

ARG PYTHON_VERSION=3.11

# ---------------------------------------------------------------- builder
FROM python:${PYTHON_VERSION}-slim AS builder
RUN apt-get update \
    && apt-get install -y --no-install-recommends g++ \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# build requirements of pyproject.toml (cmake and ninja come from PyPI)
RUN pip install --no-cache-dir "scikit-build-core>=0.11" "nanobind>=2.4" "cmake>=3.26" "ninja>=1.11"
COPY pyproject.toml README.md ./
COPY core ./core
COPY service ./service
COPY api ./api
RUN pip wheel . --no-deps --no-build-isolation -w /wheels -Cbuild-dir=/tmp/build

# ---------------------------------------------------------------- runtime
FROM python:${PYTHON_VERSION}-slim AS runtime
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    BREAKLINE_DATA_DIR=/data \
    BREAKLINE_DEMO_FILE=/opt/breakline/demo/valley.geojson
COPY --from=builder /wheels /wheels
RUN pip install --no-cache-dir /wheels/*.whl && rm -rf /wheels
# the demo surface for `breakline serve --demo` (the wheel does not ship data/)
COPY data/demo/valley.geojson /opt/breakline/demo/valley.geojson
RUN groupadd --system --gid 10001 breakline \
    && useradd --system --uid 10001 --gid breakline --home-dir /data --shell /usr/sbin/nologin breakline \
    && mkdir -p /data && chown breakline:breakline /data
USER breakline
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status == 200 else 1)"]
CMD ["breakline", "serve", "--host", "0.0.0.0", "--data-dir", "/data"]
