"""OGC API – Processes – Part 1: Core (OGC 18-062r2) at ``/ogcapi``: the real server over HTTP, and OWSLib.

One test per requirement class the server declares (core,
ogc-process-description, json, job-list, dismiss), each checking the
status codes, media types, required members and link relations the
standard's requirements name; then the processes' results against
``/v1``, pygeoapi's known failures (a job polled right after the 201,
#1672; an unknown job id, #1279; binary results, #1798; dismiss of a
running job, #2236), a job across a restart, and OWSLib as the client.
"""

from __future__ import annotations

import json
import time
from typing import Any

import httpx
import pytest

CONF = "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/"
REL = "http://www.opengis.net/def/rel/ogc/1.0/"
EXC = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"
STATUS = {"accepted", "running", "successful", "failed", "dismissed"}
CONTROL = {"sync-execute", "async-execute", "dismiss"}
ASYNC = {"Prefer": "respond-async"}
PROCESS_IDS = {"echo", "elevations", "contours", "dem", "build-surface"}
POINTS = [[2600020.0, 1200030.0], [2600050.5, 1200050.5], [2600090.0, 1200012.0], [0.0, 0.0]]


def _surface(client: httpx.Client, fc: dict[str, Any]) -> str:
    r = client.post("/v1/surfaces", content=json.dumps(fc), headers={"Content-Type": "application/geo+json"})
    assert r.status_code == 201, r.text
    return str(r.json()["id"])


def _json(r: httpx.Response, status: int = 200) -> Any:
    """``r``'s JSON body; ``r`` has ``status`` and is ``application/json`` (requirement class json)."""
    assert r.status_code == status, (r.status_code, r.text)
    assert r.headers["content-type"].split(";")[0] == "application/json", r.headers["content-type"]
    return r.json()


def _exception(r: httpx.Response, status: int, name: str) -> dict[str, Any]:
    """``r`` is the standard's exception ``name``: an RFC 7807 problem with its type URI."""
    assert r.status_code == status, (r.status_code, r.text)
    assert r.headers["content-type"].startswith("application/problem+json"), r.headers["content-type"]
    body = r.json()
    assert body["type"] == EXC + name, body
    assert {"title", "status", "detail"} <= body.keys()
    return dict(body)


def _rels(links: list[dict[str, Any]]) -> dict[str, str]:
    for link in links:
        assert {"href", "rel"} <= link.keys(), link
    return {link["rel"]: link["href"] for link in links}


def _status_info(info: dict[str, Any], job_id: str | None = None) -> None:
    """``info`` is a statusInfo (``statusInfo.yaml``): the required members and the optional ones typed."""
    assert {"jobID", "status", "type"} <= info.keys(), info
    assert info["type"] == "process"
    assert info["status"] in STATUS
    if job_id is not None:
        assert info["jobID"] == job_id
    assert 0 <= info["progress"] <= 100 and isinstance(info["progress"], int)
    assert "id" not in info  # the pre-1.0 member name (pygeoapi until #2198)
    _rels(info["links"])


def _execute(
    client: httpx.Client, process: str, inputs: dict[str, Any], response: str | None = None, **kw: Any
) -> httpx.Response:
    body: dict[str, Any] = {"inputs": inputs}
    if response is not None:
        body["response"] = response
    return client.post(f"/ogcapi/processes/{process}/execution", json=body, **kw)


def _wait(client: httpx.Client, job_id: str, until: set[str], timeout: float = 120.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        info = _json(client.get(f"/ogcapi/jobs/{job_id}"))  # never a 404 while the job exists
        _status_info(info, job_id)
        if info["status"] in until:
            return dict(info)
        assert time.monotonic() < deadline, info
        time.sleep(0.02)


def _submit(client: httpx.Client, process: str, inputs: dict[str, Any]) -> dict[str, Any]:
    """An asynchronous execution: 201, ``Location``, ``Preference-Applied`` and the statusInfo."""
    r = _execute(client, process, inputs, headers=ASYNC)
    info = _json(r, 201)
    _status_info(info)
    assert r.headers["preference-applied"] == "respond-async"
    assert r.headers["location"].endswith(f"/ogcapi/jobs/{info['jobID']}")
    assert info["processID"] == process
    return dict(info)


# ---------------------------------------------------------------- requirement classes


def test_core(client: httpx.Client) -> None:
    """/conf/core: landing page, conformance, process list, execution (sync and async), status, results, exceptions."""
    landing = _json(client.get("/ogcapi"))
    rels = _rels(landing["links"])
    for rel in ("self", "service-desc", "service-doc", REL + "conformance", REL + "processes", REL + "job-list"):
        assert rel in rels, (rel, rels)
    assert client.get(rels["service-desc"]).json()["paths"]["/ogcapi/processes/{process_id}/execution"]
    assert client.get(rels["service-doc"]).status_code == 200
    conf = _json(client.get(rels[REL + "conformance"]))["conformsTo"]
    assert CONF + "core" in conf
    listed = _json(client.get(rels[REL + "processes"]))
    assert {p["id"] for p in listed["processes"]} == PROCESS_IDS
    _rels(listed["links"])

    # sync: raw (the default) is the output itself, document is {output id: value}
    r = _execute(client, "echo", {"message": "hello"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/plain") and r.text == "hello"
    assert _json(_execute(client, "echo", {"message": "hello"}, "document")) == {"message": "hello"}

    # async: 201 + Location + statusInfo; polled at once (pygeoapi #1672); results once successful
    info = _submit(client, "echo", {"message": "later"})
    _json(client.get(f"/ogcapi/jobs/{info['jobID']}"))
    done = _wait(client, info["jobID"], {"successful", "failed"})
    assert done["status"] == "successful" and done["progress"] == 100
    assert {"created", "started", "finished", "updated"} <= done.keys()
    assert _rels(done["links"])[REL + "results"].endswith(f"/ogcapi/jobs/{info['jobID']}/results")
    assert _json(client.get(f"/ogcapi/jobs/{info['jobID']}/results")) == {"message": "later"}

    # results of a running job: 404 result-not-ready
    slow = _submit(client, "echo", {"message": "slow", "pause": 5})
    _exception(client.get(f"/ogcapi/jobs/{slow['jobID']}/results"), 404, "result-not-ready")
    assert _json(client.delete(f"/ogcapi/jobs/{slow['jobID']}"))["status"] == "dismissed"  # leaves nothing running

    # exceptions: no-such-process, no-such-job (pygeoapi #1279 gave a 500), bad inputs are 4xx
    _exception(client.get("/ogcapi/processes/nope"), 404, "no-such-process")
    _exception(_execute(client, "nope", {}), 404, "no-such-process")
    for job_id in ("0" * 32, "not-a-job-id", "x" * 300):
        _exception(client.get(f"/ogcapi/jobs/{job_id}"), 404, "no-such-job")
        _exception(client.get(f"/ogcapi/jobs/{job_id}/results"), 404, "no-such-job")
    for bad in ({}, {"message": 5}, {"message": "a", "extra": 1}, {"message": "a", "pause": -1}):
        assert _execute(client, "echo", bad).status_code == 400
    assert client.post("/ogcapi/processes/echo/execution", content=b"{").status_code == 400


def test_ogc_process_description(client: httpx.Client) -> None:
    """/conf/ogc-process-description: summaries and descriptions, inputs and outputs as JSON Schema."""
    for summary in _json(client.get("/ogcapi/processes"))["processes"]:
        assert {"id", "version", "jobControlOptions", "outputTransmission", "links"} <= summary.keys()
        assert set(summary["jobControlOptions"]) <= CONTROL
        assert set(summary["outputTransmission"]) <= {"value", "reference"}
        desc = _json(client.get(_rels(summary["links"])["self"]))
        assert desc["id"] == summary["id"]
        assert desc["inputs"] and desc["outputs"]
        for item in [*desc["inputs"].values(), *desc["outputs"].values()]:
            assert isinstance(item["schema"], dict) and item["schema"], item
        for input_ in desc["inputs"].values():
            assert isinstance(input_["minOccurs"], int) and input_["maxOccurs"] >= max(1, input_["minOccurs"])
    echo = _json(client.get("/ogcapi/processes/echo"))
    assert echo["inputs"]["message"]["schema"]["type"] == "string" and echo["inputs"]["message"]["minOccurs"] == 1
    assert echo["inputs"]["pause"]["minOccurs"] == 0
    elev = _json(client.get("/ogcapi/processes/elevations"))
    assert elev["inputs"]["points"]["schema"]["type"] == "array"
    assert "$ref" not in json.dumps(elev)  # every schema in place
    assert _json(client.get("/ogcapi/processes/dem"))["outputTransmission"] == ["reference"]


def test_json(client: httpx.Client) -> None:
    """/conf/json: every resource of the API answers application/json (errors: problem+json)."""
    paths = ["/ogcapi", "/ogcapi/conformance", "/ogcapi/processes", "/ogcapi/jobs"]
    paths += [f"/ogcapi/processes/{p}" for p in sorted(PROCESS_IDS)]
    for path in paths:
        assert isinstance(_json(client.get(path, headers={"Accept": "application/json"})), dict)
    assert CONF + "json" in _json(client.get("/ogcapi/conformance"))["conformsTo"]


def test_job_list(client: httpx.Client) -> None:
    """/conf/job-list: ``GET /jobs`` lists statusInfo documents, the new job among them."""
    assert CONF + "job-list" in _json(client.get("/ogcapi/conformance"))["conformsTo"]
    info = _submit(client, "echo", {"message": "listed"})
    listing = _json(client.get("/ogcapi/jobs"))
    _rels(listing["links"])
    for job in listing["jobs"]:
        _status_info(job)
    assert info["jobID"] in {j["jobID"] for j in listing["jobs"]}
    _wait(client, info["jobID"], {"successful"})
    # the standard's filters: processID, status, type, limit
    for query, listed in (
        ({"processID": "echo"}, True),
        ({"processID": ["dem", "echo"], "status": "successful", "type": "process"}, True),
        ({"processID": "dem"}, False),
        ({"processID": "nope"}, False),
        ({"status": ["running", "failed"]}, False),
    ):
        found = _json(client.get("/ogcapi/jobs", params=query))["jobs"]
        assert (info["jobID"] in {j["jobID"] for j in found}) == listed, query
        wanted = query.get("processID")
        if wanted is not None:
            assert {j["processID"] for j in found} <= set([wanted] if isinstance(wanted, str) else wanted), query
    assert len(_json(client.get("/ogcapi/jobs", params={"limit": 1}))["jobs"]) == 1
    assert client.get("/ogcapi/jobs", params={"status": "done"}).status_code == 422


def test_dismiss_running_job(client: httpx.Client) -> None:
    """/conf/dismiss: DELETE stops a running job (pygeoapi #2236), 200 dismissed, then 404 no-such-job."""
    assert CONF + "dismiss" in _json(client.get("/ogcapi/conformance"))["conformsTo"]
    info = _submit(client, "echo", {"message": "long", "pause": 30})
    _wait(client, info["jobID"], {"running"})
    gone = _json(client.delete(f"/ogcapi/jobs/{info['jobID']}"))
    _status_info(gone, info["jobID"])
    assert gone["status"] == "dismissed"
    # stopped, not left running: the queue no longer has it (a job is deleted only once it has ended)
    assert client.get(f"/v1/jobs/{info['jobID']}").status_code == 404
    _exception(client.get(f"/ogcapi/jobs/{info['jobID']}"), 404, "no-such-job")
    _exception(client.delete(f"/ogcapi/jobs/{info['jobID']}"), 404, "no-such-job")
    # a queued job and a finished one are dismissed too
    done = _submit(client, "echo", {"message": "done"})
    _wait(client, done["jobID"], {"successful"})
    assert _json(client.delete(f"/ogcapi/jobs/{done['jobID']}"))["status"] == "dismissed"
    _exception(client.get(f"/ogcapi/jobs/{done['jobID']}/results"), 404, "no-such-job")


# ---------------------------------------------------------------- the processes


def test_elevations_and_contours_match_v1(client: httpx.Client, synthetic: dict[str, Any]) -> None:
    sid = _surface(client, synthetic)
    v1 = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": POINTS}).json()["z"]
    inputs = {"surface": sid, "points": POINTS}
    assert _json(_execute(client, "elevations", inputs)) == v1
    assert _json(_execute(client, "elevations", inputs, "document")) == {"z": v1}
    job = _submit(client, "elevations", inputs)
    assert _wait(client, job["jobID"], {"successful", "failed"})["status"] == "successful"
    assert _json(client.get(f"/ogcapi/jobs/{job['jobID']}/results")) == {"z": v1}

    contours = _execute(client, "contours", {"surface": sid, "interval": 1.0, "crs": "EPSG:2056"})
    assert contours.status_code == 200 and contours.headers["content-type"] == "application/geo+json"
    fc = contours.json()
    assert fc["type"] == "FeatureCollection" and fc["features"]
    job = _submit(client, "contours", {"surface": sid, "interval": 1.0, "crs": "EPSG:2056"})
    _wait(client, job["jobID"], {"successful"})
    assert _json(client.get(f"/ogcapi/jobs/{job['jobID']}/results"))["contours"]["features"] == fc["features"]

    assert _execute(client, "elevations", {"surface": "0" * 32, "points": POINTS}).status_code == 404
    assert _execute(client, "elevations", {"surface": "0" * 32, "points": POINTS}, headers=ASYNC).status_code == 404


def test_failed_job_results_are_its_own_exception(client: httpx.Client, synthetic: dict[str, Any], limits: Any) -> None:
    sid = _surface(client, synthetic)
    many = {"surface": sid, "points": [[2600050.0, 1200050.0]] * (limits["elevation_points"] + 1)}
    assert _execute(client, "elevations", many).status_code == 413
    job = _submit(client, "elevations", many)
    assert _wait(client, job["jobID"], {"successful", "failed"})["status"] == "failed"
    r = client.get(f"/ogcapi/jobs/{job['jobID']}/results")
    assert r.status_code == 413 and r.headers["content-type"].startswith("application/problem+json")
    assert "BREAKLINE_MAX_ELEVATION_POINTS" in r.json()["detail"]


def test_dem_binary_results_by_reference(client: httpx.Client, synthetic: dict[str, Any]) -> None:
    """Binary outputs (pygeoapi #1798): a reference to the COG, sync (the cached product) and async."""
    sid = _surface(client, synthetic)
    inputs = {"surface": sid, "resolution": 2.0}
    ref = _json(_execute(client, "dem", inputs, "document"))["dem"]
    assert ref["type"].startswith("image/tiff") and f"/v1/surfaces/{sid}/dem?resolution=2.0" in ref["href"]
    product = client.get(ref["href"])
    assert product.status_code == 200 and product.content[:4] == b"II*\x00"
    raw = _execute(client, "dem", inputs)
    assert raw.status_code == 204 and ref["href"] in raw.headers["link"]
    job = _submit(client, "dem", inputs)
    _wait(client, job["jobID"], {"successful"})
    href = _json(client.get(f"/ogcapi/jobs/{job['jobID']}/results"))["dem"]["href"]
    tif = client.get(href)
    assert tif.status_code == 200 and tif.content == product.content
    r = _execute(client, "dem", {"surface": sid, "resolution": 1e-9})
    assert r.status_code == 422, r.text  # the raster limit of /v1, before any work


def test_build_surface_sync_and_async(client: httpx.Client, synthetic: dict[str, Any]) -> None:
    out = _json(_execute(client, "build-surface", {"geojson": synthetic}))
    surface = client.get(_rels(out["links"])["related"])
    assert surface.status_code == 200 and surface.json()["id"] == out["id"]
    job = _submit(client, "build-surface", {"geojson": synthetic, "options": {"max_edge_length": 50.0}})
    _wait(client, job["jobID"], {"successful"})
    built = _json(client.get(f"/ogcapi/jobs/{job['jobID']}/results"))["surface"]
    assert client.get(f"/v1/surfaces/{built['id']}").json()["options"]["max_edge_length"] == 50.0
    assert _execute(client, "build-surface", {"geojson": {"type": "Point"}}).status_code in (400, 422)


def test_job_survives_restart(start_server: Any, tmp_path: Any) -> None:
    data = tmp_path / "data"
    with start_server(data).client() as c:
        job = _submit(c, "echo", {"message": "kept"})
        _wait(c, job["jobID"], {"successful"})
    with start_server(data).client() as c:
        assert _json(c.get(f"/ogcapi/jobs/{job['jobID']}"))["status"] == "successful"
        assert _json(c.get(f"/ogcapi/jobs/{job['jobID']}/results")) == {"message": "kept"}


# ---------------------------------------------------------------- OWSLib


def test_owslib_lists_describes_executes(server: Any, client: httpx.Client, synthetic: dict[str, Any]) -> None:
    """OWSLib's client (owslib.ogcapi.processes) against the server; it has no job polling: httpx polls."""
    processes = pytest.importorskip("owslib.ogcapi.processes")
    api = processes.Processes(server.url + "/ogcapi/")
    assert {p["id"] for p in api.processes()} == PROCESS_IDS
    assert api.process("elevations")["inputs"]["surface"]["minOccurs"] == 1
    assert api.execute("echo", {"message": "owslib"}) == {"message": "owslib"}
    sid = _surface(client, synthetic)
    v1 = client.post(f"/v1/surfaces/{sid}/elevations", json={"points": POINTS}).json()["z"]
    assert api.execute("elevations", {"surface": sid, "points": POINTS}) == {"z": v1}
    info = api.execute("elevations", {"surface": sid, "points": POINTS}, async_=True)
    _status_info(info)
    assert api.response_headers["Preference-Applied"] == "respond-async"
    _wait(client, info["jobID"], {"successful"})
    assert _json(client.get(api.response_headers["Location"] + "/results")) == {"z": v1}
