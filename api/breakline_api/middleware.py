"""ASGI middlewares: API-key authentication, the request body limit, and HEAD.

The first two run before routing and body parsing, so a refused request
costs no work: a missing key is refused before its body is read, and a
body over the limit is refused from its ``Content-Length`` at once, or,
streamed without one, as soon as the bytes read pass the limit.

:class:`HeadMiddleware` answers HEAD wherever GET is routed (RFC 9110
section 9.3.2).
"""

from __future__ import annotations

import hmac
from collections.abc import Sequence

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import BodyTooLarge, problem_response

__all__ = ["HEAD_REQUEST", "PUBLIC_PATHS", "ApiKeyMiddleware", "BodyLimitMiddleware", "HeadMiddleware"]

# reachable without a key: liveness and the API description
PUBLIC_PATHS = frozenset({"/healthz", "/openapi.json", "/docs", "/docs/oauth2-redirect", "/redoc"})


def _header(scope: Scope, name: bytes) -> str | None:
    for k, v in scope.get("headers", ()):
        if k.lower() == name:
            return str(v.decode("latin-1"))
    return None


class ApiKeyMiddleware:
    """401 problem unless the request carries one of ``keys``.

    The key goes in ``X-API-Key: <key>`` or ``Authorization: Bearer <key>``,
    as its UTF-8 bytes (a header is bytes; a non-ASCII key is sent in UTF-8).
    No keys configured: every request passes.
    """

    def __init__(self, app: ASGIApp, keys: Sequence[str]) -> None:
        self.app = app
        self.keys = [k.encode("utf-8") for k in keys]

    def _ok(self, given: str | None) -> bool:
        if not given:
            return False
        # the header's own bytes (it was decoded as latin-1, which maps each byte to one character):
        # the keys are compared as their UTF-8 bytes, so a non-ASCII key sent as UTF-8 matches
        g = given.encode("latin-1")
        ok = False
        for k in self.keys:  # compare with every key: time does not depend on which matched
            ok |= hmac.compare_digest(g, k)
        return ok

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or not self.keys or scope.get("path") in PUBLIC_PATHS:
            await self.app(scope, receive, send)
            return
        key = _header(scope, b"x-api-key")
        auth = _header(scope, b"authorization")
        if key is None and auth is not None:
            scheme, _, token = auth.partition(" ")
            key = token.strip() if scheme.lower() == "bearer" else None
        if self._ok(key):
            await self.app(scope, receive, send)
            return
        detail = (
            "no API key: send it in the X-API-Key header or as Authorization: Bearer <key>"
            if key is None
            else "the API key is not valid"
        )
        response = problem_response(
            401,
            "unauthorized",
            detail,
            scope.get("path", ""),
            headers={"WWW-Authenticate": 'Bearer realm="breakline"'},
        )
        await response(scope, receive, send)


class BodyLimitMiddleware:
    """413 problem for a request body over ``limit`` bytes, before it is parsed."""

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path = scope.get("path", "")
        length = _header(scope, b"content-length")
        if length is not None:
            try:
                n = int(length)
            except ValueError:
                n = -1
            if n < 0:
                response = problem_response(400, "bad-request", f"invalid Content-Length header {length!r}", path)
                await response(scope, receive, send)
                return
            if n > self.limit:
                exc = BodyTooLarge(self.limit, n)
                response = problem_response(
                    413, exc.kind, str(exc.detail), path, exc.title, {"Connection": "close"}, exc.extra
                )
                await response(scope, receive, send)
                return

        seen = 0
        started = False

        async def limited_receive() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    raise BodyTooLarge(self.limit, seen)
            return message

        async def tracking_send(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, limited_receive, tracking_send)
        except BodyTooLarge as exc:  # raised outside a route (normally the route's handler answers)
            if started:
                raise
            response = problem_response(
                413, exc.kind, str(exc.detail), path, exc.title, {"Connection": "close"}, exc.extra
            )
            await response(scope, receive, send)


#: scope key set on a HEAD request routed as GET: a response that can skip producing its body reads it
HEAD_REQUEST = "breakline.head"


class HeadMiddleware:
    """HEAD is routed as GET and answered with GET's status and headers, without the body.

    The routes declare GET only (FastAPI does not add HEAD, Starlette's
    routes do): running the GET and dropping its body gives HEAD the very
    headers GET sends, ``Content-Length`` included, on every GET route at
    once. The scope carries :data:`HEAD_REQUEST`, so a file response can
    skip reading the file. A method without a GET route still gets its 405.
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope.get("method") != "HEAD":
            await self.app(scope, receive, send)
            return
        finished = False

        async def headers_only(message: Message) -> None:
            nonlocal finished
            if message["type"] != "http.response.body":
                await send(message)
            elif not message.get("more_body", False) and not finished:
                finished = True
                await send({"type": "http.response.body", "body": b"", "more_body": False})

        await self.app({**scope, "method": "GET", HEAD_REQUEST: True}, receive, headers_only)
