#!/usr/bin/env bash
# What docker/Dockerfile does, without Docker: build the wheel (fresh build
# dir), install it into a fresh venv, start `breakline serve` from outside
# the source tree, then check /healthz and one build + elevations request.
#
#   docker/smoke.sh [PYTHON]      (default python3; needs g++ and network for pip)
#
# Environment: SMOKE_DIR (default: a new temp dir, removed at exit),
# SMOKE_PORT (default: a free port).
set -euo pipefail

PY=${1:-python3}
REPO=$(cd "$(dirname "$0")/.." && pwd)
DIR=${SMOKE_DIR:-$(mktemp -d)}
[[ -z ${SMOKE_DIR:-} ]] && trap 'kill "${PID:-}" 2>/dev/null || true; rm -rf "$DIR"' EXIT \
                        || trap 'kill "${PID:-}" 2>/dev/null || true' EXIT
t0=$(date +%s)
step() { echo "smoke: [$(( $(date +%s) - t0 )) s] $*"; }

step "builder: venv with the build requirements"
"$PY" -m venv "$DIR/build-venv"
"$DIR/build-venv/bin/pip" install -q --upgrade pip  # -C needs pip >= 22.1
"$DIR/build-venv/bin/pip" install -q "scikit-build-core>=0.11" "nanobind>=2.4" "cmake>=3.26" "ninja>=1.11"
step "builder: pip wheel"
(cd "$REPO" && "$DIR/build-venv/bin/pip" wheel . -q --no-deps --no-build-isolation -w "$DIR/wheels" -Cbuild-dir="$DIR/build")

step "runtime: fresh venv, install the wheel"
"$PY" -m venv "$DIR/venv"
"$DIR/venv/bin/pip" install -q --upgrade pip
"$DIR/venv/bin/pip" install -q "$DIR"/wheels/*.whl

PORT=${SMOKE_PORT:-$("$PY" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}
step "runtime: breakline serve on 127.0.0.1:$PORT"
mkdir -p "$DIR/data"
(cd "$DIR" && exec "$DIR/venv/bin/breakline" serve --host 127.0.0.1 --port "$PORT" --data-dir "$DIR/data" \
    --log-level warning --no-access-log) >"$DIR/server.log" 2>&1 &
PID=$!

"$DIR/venv/bin/python" - "$PORT" "$REPO/data/demo/valley.geojson" <<'PYEOF'
import json, sys, time, urllib.request
port, demo = sys.argv[1], sys.argv[2]
base = f"http://127.0.0.1:{port}"
def call(method, path, body=None, ctype="application/json"):
    req = urllib.request.Request(base + path, data=body, method=method, headers={"Content-Type": ctype})
    with urllib.request.urlopen(req, timeout=60) as r:
        return r.status, json.loads(r.read())
deadline = time.monotonic() + 60
while True:
    try:
        status, health = call("GET", "/healthz")
        break
    except OSError:
        if time.monotonic() > deadline:
            sys.exit("smoke: the server did not answer /healthz")
        time.sleep(0.2)
assert status == 200 and health["status"] == "ok", health
status, meta = call("POST", "/v1/surfaces", open(demo, "rb").read(), "application/geo+json")
assert status == 201, meta
x0, y0, x1, y1 = meta["bbox"]
pts = {"points": [[(x0 + x1) / 2, (y0 + y1) / 2], [x0 - 1e4, y0 - 1e4]]}
status, z = call("POST", f"/v1/surfaces/{meta['id']}/elevations", json.dumps(pts).encode())
assert status == 200 and isinstance(z["z"][0], float) and z["z"][1] is None, z
print(f"smoke: healthz ok (version {health['version']}), surface {meta['id']}, z = {z['z']}")
PYEOF
step "ok"
