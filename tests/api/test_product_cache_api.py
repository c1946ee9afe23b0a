"""Products as cached resources, over HTTP against the real server: validators, 304, ranges, HEAD, the cache.

Builds and hits are read from ``/metrics`` (``breakline_product_builds_total``,
``breakline_product_cache_hits_total``), the bytes a client moved from
``breakline_http_response_bytes_total``; counters are cumulative over a
data dir's life, so each test compares them before and after.
"""

from __future__ import annotations

import hashlib
import re
import threading
import time
from email.utils import formatdate
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

DEMO_DIR = Path(__file__).resolve().parents[2] / "data" / "demo"
DEM = "/v1/surfaces/{sid}/dem"


def _create(client: httpx.Client, fc: dict[str, Any]) -> str:
    r = client.post("/v1/surfaces", json=fc)
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


def _metric(client: httpx.Client, name: str, **labels: str) -> float:
    """Sum of the samples of ``name`` whose labels include ``labels``."""
    total = 0.0
    for line in client.get("/metrics").text.splitlines():
        m = re.match(rf"^{re.escape(name)}(\{{.*\}})? (\S+)$", line)
        if m and all(f'{k}="{v}"' in (m.group(1) or "") for k, v in labels.items()):
            total += float(m.group(2))
    return total


def _builds(client: httpx.Client, kind: str) -> float:
    return _metric(client, "breakline_product_builds_total", kind=kind)


def _hits(client: httpx.Client, kind: str) -> float:
    return _metric(client, "breakline_product_cache_hits_total", kind=kind)


def _parts(r: httpx.Response) -> list[tuple[str, bytes]]:
    """The (Content-Range, body) parts of a multipart/byteranges response."""
    ctype = r.headers["content-type"]
    assert ctype.startswith("multipart/byteranges; boundary="), ctype
    boundary = ctype.split("boundary=", 1)[1].encode()
    out = []
    for chunk in r.content.split(b"--" + boundary)[1:]:
        if chunk.startswith(b"--"):
            break
        head, _, body = chunk.partition(b"\r\n\r\n")
        crange = re.search(rb"Content-Range: (.+)", head)
        assert crange is not None, head
        out.append((crange.group(1).decode().strip(), body.removesuffix(b"\r\n")))
    return out


@pytest.fixture()
def dem_url(client: httpx.Client, synthetic: dict[str, Any]) -> str:
    return DEM.format(sid=_create(client, synthetic)) + "?resolution=1"


# ---------------------------------------------------------------- validators and 304


def test_etag_is_the_content_hash_and_stable_across_requests_and_restarts(
    start_server: Any, synthetic: dict[str, Any], tmp_path: Path
) -> None:
    srv = start_server(tmp_path / "data")
    with srv.client() as c:
        url = DEM.format(sid=_create(c, synthetic)) + "?resolution=2"
        first = c.get(url)
        assert first.status_code == 200
        again = c.get(url)
        etag = first.headers["etag"]
        assert etag == f'"{hashlib.sha256(first.content).hexdigest()}"'
        assert again.headers["etag"] == etag and again.content == first.content
        assert again.headers["last-modified"] == first.headers["last-modified"]
        assert first.headers["cache-control"] == "private, max-age=0, must-revalidate"
        assert first.headers["accept-ranges"] == "bytes"
        builds = _builds(c, "dem")
        # the same product asked with the parameters written differently is the same product
        assert c.get(url.replace("resolution=2", "resolution=2.000")).headers["etag"] == etag
        assert _builds(c, "dem") == builds
    srv.stop()
    srv.start()
    with srv.client() as c:
        r = c.get(url, headers={"If-None-Match": etag})
        assert r.status_code == 304, r.status_code
        assert r.headers["etag"] == etag and r.headers["last-modified"] == first.headers["last-modified"]
        assert c.get(url).headers["etag"] == etag
        assert _builds(c, "dem") == builds  # served from the disk, not rebuilt


def test_if_none_match_and_if_modified_since(client: httpx.Client, dem_url: str) -> None:
    r = client.get(dem_url)
    etag, modified = r.headers["etag"], r.headers["last-modified"]
    for inm in (etag, f"W/{etag}", f'"other", {etag}', "*"):
        r304 = client.get(dem_url, headers={"If-None-Match": inm})
        assert r304.status_code == 304, inm
        assert r304.content == b""
        assert r304.headers["etag"] == etag and r304.headers["cache-control"]
    assert client.get(dem_url, headers={"If-None-Match": '"other"'}).status_code == 200
    assert client.get(dem_url, headers={"If-Modified-Since": modified}).status_code == 304
    earlier = formatdate(time.time() - 3600, usegmt=True)
    assert client.get(dem_url, headers={"If-Modified-Since": earlier}).status_code == 200
    # If-None-Match takes precedence over If-Modified-Since (RFC 9110 section 13.2.2)
    both = {"If-None-Match": '"other"', "If-Modified-Since": modified}
    assert client.get(dem_url, headers=both).status_code == 200
    assert client.get(dem_url, headers={"If-Modified-Since": "not a date"}).status_code == 200


# ---------------------------------------------------------------- ranges


def test_if_range_and_range(client: httpx.Client, dem_url: str) -> None:
    full = client.get(dem_url)
    etag, size = full.headers["etag"], len(full.content)
    r = client.get(dem_url, headers={"Range": "bytes=100-199", "If-Range": etag})
    assert r.status_code == 206
    assert r.headers["content-range"] == f"bytes 100-199/{size}"
    assert r.content == full.content[100:200]
    r = client.get(dem_url, headers={"Range": "bytes=100-199", "If-Range": full.headers["last-modified"]})
    assert r.status_code == 206 and r.content == full.content[100:200]
    # another version: the whole (current) file
    for other in ('"0123"', f"W/{etag}", "Thu, 01 Jan 2015 00:00:00 GMT"):
        r = client.get(dem_url, headers={"Range": "bytes=100-199", "If-Range": other})
        assert r.status_code == 200, other
        assert r.content == full.content


def test_single_multiple_and_unsatisfiable_ranges(client: httpx.Client, dem_url: str, problem: Any) -> None:
    full = client.get(dem_url).content
    size = len(full)
    r = client.get(dem_url, headers={"Range": "bytes=-10"})
    assert r.status_code == 206 and r.content == full[-10:]
    r = client.get(dem_url, headers={"Range": f"bytes={size - 5}-{size + 100}"})
    assert r.status_code == 206 and r.content == full[-5:]
    assert r.headers["content-range"] == f"bytes {size - 5}-{size - 1}/{size}"

    r = client.get(dem_url, headers={"Range": "bytes=0-9, 50-59, 1000-"})
    assert r.status_code == 206
    parts = _parts(r)
    assert parts == [
        (f"bytes 0-9/{size}", full[0:10]),
        (f"bytes 50-59/{size}", full[50:60]),
        (f"bytes 1000-{size - 1}/{size}", full[1000:]),
    ]
    assert int(r.headers["content-length"]) == len(r.content)
    # an unsatisfiable range among satisfiable ones is left out
    r = client.get(dem_url, headers={"Range": f"bytes=0-3, {size + 10}-"})
    assert r.status_code == 206 and r.content == full[:4]

    r = client.get(dem_url, headers={"Range": f"bytes={size}-"})
    problem(r, 416, f"{size} bytes")
    assert r.headers["content-range"] == f"bytes */{size}"
    # not ranges this server knows: ignored (RFC 9110 section 14.2), the whole file
    for ignored in ("items=0-5", "bytes=5-2", "bytes=abc", "bytes=1-2-3"):
        r = client.get(dem_url, headers={"Range": ignored})
        assert r.status_code == 200, ignored
        assert r.content == full


def test_contours_mesh_preview_are_ranged_files(client: httpx.Client, synthetic: dict[str, Any]) -> None:
    sid = _create(client, synthetic)
    for path in (
        f"/v1/surfaces/{sid}/contours?interval=1",
        f"/v1/surfaces/{sid}/contours?interval=1&filled=true",
        f"/v1/surfaces/{sid}/mesh?format=obj",
        f"/v1/surfaces/{sid}/preview.png?width=64&height=48",
    ):
        full = client.get(path)
        assert full.status_code == 200, (path, full.text)
        assert full.headers["accept-ranges"] == "bytes" and full.headers["etag"]
        r = client.get(path, headers={"Range": "bytes=10-29", "If-Range": full.headers["etag"]})
        assert r.status_code == 206, path
        assert r.content == full.content[10:30]
    assert client.get(f"/v1/surfaces/{sid}/contours?interval=1").json()["type"] == "FeatureCollection"


# ---------------------------------------------------------------- HEAD


def _fill(path: str, ids: dict[str, str]) -> str:
    return re.sub(r"\{(\w+)\}", lambda m: ids[m.group(1)], path)


#: the required query parameters of the GET routes that have some
REQUIRED_QUERY = {"/contours": "interval=2", "/mesh": "format=ply"}


def test_head_on_every_get_route(client: httpx.Client, synthetic: dict[str, Any]) -> None:
    sid = _create(client, synthetic)
    r = client.post("/v1/jobs", json={"type": "dem", "surface": sid, "params": {"resolution": 5.0}})
    assert r.status_code == 202, r.text
    job_id = r.json()["id"]
    deadline = time.monotonic() + 60
    while client.get(f"/v1/jobs/{job_id}").json()["status"] != "succeeded":
        assert time.monotonic() < deadline
        time.sleep(0.05)
    paths = client.get("/openapi.json").json()["paths"]
    gets = [p for p, ops in paths.items() if "get" in ops]
    assert len(gets) >= 12, gets
    for template in [*gets, "/openapi.json", "/docs", "/redoc"]:  # and the API's description
        url = _fill(template, {"surface_id": sid, "job_id": job_id, "process_id": "echo"})
        query = next((q for suffix, q in REQUIRED_QUERY.items() if template.endswith(suffix)), "")
        if query:
            url += "?" + query
        got = client.get(url)
        head = client.head(url)
        assert got.status_code == 200, (url, got.text)
        assert head.status_code == got.status_code, url
        assert head.content == b"", url
        ignore = {"date"} | ({"content-length"} if template == "/metrics" else set())  # /metrics counts requests
        g = {k: v for k, v in got.headers.items() if k not in ignore}
        h = {k: v for k, v in head.headers.items() if k not in ignore}
        assert h == g, (url, h, g)
        assert int(head.headers.get("content-length", len(got.content))) == len(got.content) or template == "/metrics"
    # a 404 is a 404 with HEAD too; a route without GET has no HEAD either
    assert client.head("/v1/surfaces/" + "0" * 32).status_code == 404
    assert client.head(f"/v1/surfaces/{sid}/elevations").status_code == 405


# ---------------------------------------------------------------- the cache


def test_concurrent_first_requests_build_once(client: httpx.Client, synthetic: dict[str, Any]) -> None:
    url = DEM.format(sid=_create(client, synthetic)) + "?resolution=0.1"  # about 1000 x 1000 pixels
    builds, hits = _builds(client, "dem"), _hits(client, "dem")
    n = 6
    barrier = threading.Barrier(n)
    results: list[httpx.Response] = []

    def fetch() -> None:
        with httpx.Client(base_url=str(client.base_url), timeout=120.0) as c:
            barrier.wait()
            results.append(c.get(url))

    threads = [threading.Thread(target=fetch) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [r.status_code for r in results] == [200] * n
    assert len({r.headers["etag"] for r in results}) == 1
    assert _builds(client, "dem") - builds == 1
    assert _hits(client, "dem") - hits == n - 1


def _product_files(data_dir: Path) -> list[Path]:
    return sorted(p for p in (data_dir / "products").rglob("*") if p.is_file())


def test_lru_eviction_bounded_in_bytes(start_server: Any, synthetic: dict[str, Any], tmp_path: Path) -> None:
    previews = [f"preview.png?width={w}&height=60" for w in (60, 70, 80)]
    sizes = []
    srv = start_server(tmp_path / "measure")
    with srv.client() as c:
        sid = _create(c, synthetic)
        sizes = [len(c.get(f"/v1/surfaces/{sid}/{p}").content) for p in previews]
    srv.stop()
    bound = sum(sizes) - 1  # any two fit, not all three
    data = tmp_path / "bounded"
    srv = start_server(data, env={"BREAKLINE_PRODUCT_CACHE_BYTES": str(bound)})
    with srv.client() as c:
        sid = _create(c, synthetic)
        a, b, cc = (f"/v1/surfaces/{sid}/{p}" for p in previews)
        for url in (a, b, a):  # a built, b built, a used again: b is the least recently used
            assert c.get(url).status_code == 200
        assert _builds(c, "preview") == 2 and _hits(c, "preview") == 1
        assert [len(c.get(cc).content)] == sizes[2:]  # same bytes as the other server built
        assert _metric(c, "breakline_product_evictions_total") == 1
        files = _product_files(data)
        assert len(files) == 2 and sum(f.stat().st_size for f in files) <= bound
        c.get(a)
        assert _builds(c, "preview") == 3  # a was kept
        c.get(b)
        assert _builds(c, "preview") == 4  # b was evicted: built again
        assert sum(f.stat().st_size for f in _product_files(data)) <= bound
        assert _metric(c, "breakline_product_cache_bytes") <= bound


def test_products_removed_with_their_surface(client: httpx.Client, server: Any, synthetic: dict[str, Any]) -> None:
    sid = _create(client, synthetic)
    for path in ("dem?resolution=5", "contours?interval=2", "mesh?format=stl", "preview.png?width=32&height=32"):
        assert client.get(f"/v1/surfaces/{sid}/{path}").status_code == 200
    product_dir = server.data_dir / "products" / sid
    assert len(list(product_dir.iterdir())) == 4
    assert client.delete(f"/v1/surfaces/{sid}").status_code == 204
    assert not product_dir.exists()
    assert client.get(f"/v1/surfaces/{sid}/dem?resolution=5").status_code == 404


# ---------------------------------------------------------------- GDAL


def test_gdal_reads_a_window_of_the_jacksboro_dem_cheaply(client: httpx.Client, server: Any) -> None:
    """rasterio over ``/vsicurl/``: a 256 x 256 window of the 10 m DEM moves < 10% of the file, one build."""
    rasterio = pytest.importorskip("rasterio")
    from rasterio.io import MemoryFile
    from rasterio.windows import Window

    with (DEMO_DIR / "jacksboro.csv").open("rb") as f:
        r = client.post(
            "/v1/surfaces",
            params={"crs": "EPSG:32616", "max_edge_length": 2000},
            files={"points": ("jacksboro.csv", f, "text/csv")},
        )
    assert r.status_code == 201, r.text
    path = DEM.format(sid=r.json()["id"])
    route = "/v1/surfaces/{surface_id}/dem"
    builds = _builds(client, "dem")
    sent = _metric(client, "breakline_http_response_bytes_total", route=route)
    with (
        rasterio.Env(GDAL_DISABLE_READDIR_ON_OPEN="EMPTY_DIR", GDAL_HTTP_MAX_RETRY="0"),
        rasterio.open(f"/vsicurl/{server.url}{path}?resolution=10") as ds,
    ):
        assert (ds.width, ds.height) == (3066, 3254)
        window = Window(ds.width // 2 - 128, ds.height // 2 - 128, 256, 256)
        got = ds.read(1, window=window)
    moved = _metric(client, "breakline_http_response_bytes_total", route=route) - sent
    assert _builds(client, "dem") - builds == 1
    size = int(client.head(f"{path}?resolution=10").headers["content-length"])
    assert 0 < moved < 0.1 * size, (moved, size)
    with MemoryFile(client.get(f"{path}?resolution=10").content) as mem, mem.open() as ds:
        np.testing.assert_array_equal(got, ds.read(1, window=window))
    assert _builds(client, "dem") - builds == 1
