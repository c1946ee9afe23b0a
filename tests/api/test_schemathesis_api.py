"""schemathesis against the running server's OpenAPI: no generated request is a server error.

A short bounded run in the normal suite: derandomized (the same cases
every run), 50 examples per operation, about 800 requests, some seconds.
Its findings went into test_hostile_inputs_api.py as named cases. The
server is the shared test server (real HTTP), given a surface first so
that half the ``{surface_id}`` cases reach the code past the look-up.
"""

from __future__ import annotations

from typing import Any

import pytest

schemathesis = pytest.importorskip("schemathesis")
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

SQUARE = [[0.0, 0.0, 1.0], [10.0, 0.0, 2.0], [10.0, 10.0, 3.0], [0.0, 10.0, 4.0], [5.0, 5.0, 2.5]]


def _surface(server: Any) -> str:
    with server.client() as c:
        r = c.post(
            "/v1/surfaces?crs=EPSG:2056",
            json={
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPoint", "coordinates": SQUARE}}
                ],
            },
        )
        assert r.status_code == 201, r.text
        return str(r.json()["id"])


def _with_surface(surface: str) -> Any:
    """A real surface for every other case: a random id is a 404 that tests nothing past the look-up."""

    def put(pair: tuple[Any, bool]) -> Any:
        case, real = pair
        if real and case.path_parameters and "surface_id" in case.path_parameters:
            case.path_parameters["surface_id"] = surface
        return case

    return put


@pytest.mark.slow
def test_no_generated_request_is_a_server_error(server: Any) -> None:
    surface = _surface(server)
    schema = schemathesis.openapi.from_url(server.url + "/openapi.json")
    failures: list[str] = []
    sent = 0
    for result in schema.get_all_operations():
        operation = result.ok()

        @given(case=st.tuples(operation.as_strategy(), st.booleans()).map(_with_surface(surface)))
        @settings(
            max_examples=50,
            derandomize=True,
            deadline=None,
            database=None,
            phases=[Phase.explicit, Phase.generate],
            suppress_health_check=list(HealthCheck),
        )
        def check(case: Any) -> None:
            nonlocal sent
            sent += 1
            response = case.call(base_url=server.url, timeout=60)
            if response.status_code >= 500:
                failures.append(f"{case.method} {case.formatted_path} -> {response.status_code}: {response.text[:200]}")

        check()
    assert not failures, "\n".join(failures)
    assert sent >= 600, sent  # the run is the bounded one the docstring says
    with server.client() as c:
        assert c.get("/healthz").status_code == 200
