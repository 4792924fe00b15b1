"""The FastAPI application."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable, MutableMapping, Sequence
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from starlette.middleware.cors import CORSMiddleware

from jobs.catalogs import CatalogStore
from jobs.db import make_engine
from jobs.queue import Queue
from service import problems
from service.auth import RateLimit, authenticate, client_address
from service.bodies import document_bodies
from service.problems import Problem, problem_responses
from service.routes import catalogs, examples, jobs, misc, tasks, web
from service.routes.jobs import StreamCount
from service.routes.misc import EvaluationPool
from service.settings import Settings, load_settings

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]


async def refuse(
    scope: Scope, receive: Receive, send: Send, status: int, title: str, detail: str
) -> None:
    """Answer a request a middleware turns away, as the problem+json the routes answer."""
    response = problems.problem_response(status, title, detail, scope.get("path", ""))
    await response(scope, receive, send)


def host_of(header: str) -> str:
    """The host of a Host header, without its port (``[::1]:8000`` is ``::1``)."""
    header = header.strip().lower()
    if header.startswith("["):  # an IPv6 literal
        return header[1:].split("]", 1)[0]
    return header.rsplit(":", 1)[0] if header.count(":") == 1 else header


class AllowedHosts:
    """Requests whose Host is not one of ``hosts`` are a 400 problem (DNS rebinding
    cannot reach a loopback server by another name); IPv6 literals in brackets count by
    their address."""

    def __init__(self, app: ASGIApp, hosts: Sequence[str]) -> None:
        self.app = app
        self.hosts = {h.strip().lower().strip("[]") for h in hosts if h.strip()}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] in ("http", "websocket") and "*" not in self.hosts:
            header = dict(scope["headers"]).get(b"host", b"").decode("latin-1")
            if host_of(header) not in self.hosts:
                detail = f"Host {header!r} is not served here (ARMSYNTH_ALLOWED_HOSTS)"
                await refuse(scope, receive, send, 400, "Unknown host", detail)
                return
        await self.app(scope, receive, send)


UPLOADS = frozenset({"/v1/catalogs"})  # POSTs of other media (zips), with bounds of their own


class JsonBodies:
    """A POST whose Content-Type is not JSON (``application/json`` or ``…+json``) is a
    415 problem, before its body is read; a POST without one is read as JSON. An upload
    route (`UPLOADS`) checks its own media."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] == "POST" and scope["path"] not in UPLOADS:
            given = dict(scope["headers"]).get(b"content-type", b"").decode("latin-1")
            media = given.split(";", 1)[0].strip().lower()
            if media and media != "application/json" and not media.endswith("+json"):
                detail = f"Content-Type {media!r}: the API takes application/json"
                await refuse(scope, receive, send, 415, "Unsupported media type", detail)
                return
        await self.app(scope, receive, send)


class AuthFirst:
    """A POST to the API (``/v1/``: every one needs a principal) is authenticated from
    its headers before its body is read: a request without a valid key is refused (401,
    429 past its address's failed attempts, 503 on a closed server) having cost the
    server a key lookup, not the parsing of megabytes; the principal found goes on to
    the route (`service.auth.principal`) in the request's state."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (
            scope["type"] != "http"
            or scope["method"] != "POST"
            or not scope["path"].startswith("/v1/")
        ):
            await self.app(scope, receive, send)
            return
        state = scope["app"].state
        header = dict(scope["headers"]).get(b"authorization")
        try:
            who = await asyncio.to_thread(
                authenticate,
                state.queue,
                state.failed_auth,
                client_address(scope),
                None if header is None else header.decode("latin-1"),
                state.open_without_keys,
            )
        except Problem as exc:
            response = problems.problem_response(
                exc.status, exc.title, exc.detail, scope["path"], headers=exc.headers
            )
            await self.discard(receive, state.settings.max_body_bytes)
            await response(scope, receive, send)
            return
        scope.setdefault("state", {})["principal"] = who
        await self.app(scope, receive, send)

    @staticmethod
    async def discard(receive: Receive, most: int) -> None:
        """Read the refused body to its end (up to ``most`` bytes), unparsed, before the
        refusal: a client still sending would meet a closed connection, not the answer."""
        seen = 0
        while seen <= most:
            message = await receive()
            if message["type"] != "http.request":
                return
            seen += len(message.get("body", b""))
            if not message.get("more_body", False):
                return


class StandardHeaders:
    """Every response says ``X-Content-Type-Options: nosniff`` (a browser takes no
    answer for another type than it says) and sends no referrer onwards."""

    ADDED = ((b"x-content-type-options", b"nosniff"), (b"referrer-policy", b"no-referrer"))

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", [])}
                extra = [(k, v) for k, v in self.ADDED if k not in present]
                message["headers"] = [*message.get("headers", []), *extra]
            await send(message)

        await self.app(scope, receive, with_headers)


class HeadAsGet:
    """HEAD answered wherever GET is (RFC 9110 §9.3.2): the GET's status and headers,
    no body. Event streams, which do not end, are left to answer 405."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (
            scope["type"] != "http"
            or scope["method"] != "HEAD"
            or scope["path"].endswith("/events")
        ):
            await self.app(scope, receive, send)
            return
        ended = False

        async def headless(message: Message) -> None:
            nonlocal ended
            if message["type"] == "http.response.body":
                if ended:
                    return
                ended = True
                message = {"type": "http.response.body", "body": b"", "more_body": False}
            await send(message)

        await self.app({**scope, "method": "GET"}, receive, headless)


class BodyLimit:
    """Answers 413 (problem+json) when a request body passes ``limit`` bytes (the
    routes of ``limits`` have their own), and 408 when its next part does not come
    within ``timeout_s`` (a client that declares a body and stops sending is not waited
    on forever)."""

    def __init__(
        self,
        app: ASGIApp,
        limit: int,
        timeout_s: float = 30.0,
        limits: dict[str, int] | None = None,
    ) -> None:
        self.app, self.default, self.timeout_s = app, limit, timeout_s
        self.limits = limits or {}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.limits.get(scope["path"], self.default)
        declared = dict(scope.get("headers", [])).get(b"content-length")
        too_large = f"the request body is over {limit} bytes"
        if declared is not None and declared.isdigit() and int(declared) > limit:
            await refuse(scope, receive, send, 413, "Request too large", too_large)
            return
        seen = 0
        too_big = False
        too_slow = False

        body_done = False

        async def counted() -> Message:
            nonlocal seen, too_big, too_slow, body_done
            if body_done:  # (later reads wait for a disconnect: no time limit on them)
                return await receive()
            try:
                message = await asyncio.wait_for(receive(), self.timeout_s)
            except TimeoutError:
                too_slow = True
                return {"type": "http.disconnect"}
            body_done = message["type"] != "http.request" or not message.get("more_body")
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    too_big = True
                    return {"type": "http.disconnect"}
            return message

        started = False

        async def guarded(message: Message) -> None:
            nonlocal started
            if (too_big or too_slow) and not started:
                return
            started = started or message["type"] == "http.response.start"
            await send(message)

        await self.app(scope, counted, guarded)
        if too_big and not started:
            await refuse(scope, receive, send, 413, "Request too large", too_large)
        elif too_slow and not started:
            detail = f"no body for {self.timeout_s:g} s"
            await refuse(scope, receive, send, 408, "Request timeout", detail)


def create_app(settings: Settings | None = None) -> FastAPI:
    """The API, bound to the database of ``settings`` (`Settings.database`)."""
    settings = settings or load_settings()
    app = FastAPI(
        title="armsynth",
        version="1.0.0",
        description="Design task-specific robot arms from modular parts.",
        docs_url=None,  # /docs is served from vendored files (`service.routes.web`),
        redoc_url=None,  # not from a CDN
    )
    app.state.settings = settings
    app.state.engine = make_engine(settings.database())
    app.state.queue = Queue(app.state.engine, settings.lease_s)
    app.state.catalogs = CatalogStore(
        app.state.engine,
        Path(settings.data_dir) / "catalogs",
        settings.catalog_limits(),
        settings.catalog_quota(),
    )
    app.state.streams = StreamCount()
    app.state.rate_limit = RateLimit(settings.rate_per_s, settings.rate_burst)
    # failed authentications per client address (`service.auth.authenticate`)
    app.state.failed_auth = RateLimit(settings.failed_auth_per_s, settings.failed_auth_burst)
    # whether a request may act for the open tenant when no API key exists: serve sets it
    # false when it answers beyond loopback (and was not told --insecure)
    app.state.open_without_keys = True
    app.state.not_ready = None  # why serve's local workers cannot take jobs now, if so
    app.state.evaluations = EvaluationPool(settings.max_evaluations, settings.max_evaluation_s)
    app.state.readiness = misc.ReadinessProbe()
    problems.install(app)
    document_bodies(app)
    everywhere = problem_responses(400, 405, 408, 413, 415, 422, 503)
    app.include_router(jobs.router, responses=everywhere | problem_responses(401, 404, 429))
    app.include_router(tasks.router, responses=everywhere | problem_responses(401, 429))
    app.include_router(catalogs.router, responses=everywhere | problem_responses(401, 404, 429))
    app.include_router(misc.router, responses=everywhere | problem_responses(401, 429))
    app.include_router(examples.router, responses=everywhere | problem_responses(404))
    app.include_router(web.router)
    app.mount("/web", web.web_files(), name="web")
    app.add_middleware(
        BodyLimit,
        limit=settings.max_body_bytes,
        timeout_s=settings.body_timeout_s,
        limits={"/v1/catalogs": settings.max_catalog_bytes},
    )
    app.add_middleware(HeadAsGet)
    app.add_middleware(AuthFirst)  # inside JsonBodies: a 415 needs no key lookup
    app.add_middleware(JsonBodies)
    origins = [o.strip() for o in settings.cors_origins.split(",") if o.strip()]
    if origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=origins,
            allow_methods=["GET", "POST", "DELETE"],
            allow_headers=["Authorization", "Content-Type", "Idempotency-Key", "If-None-Match"],
            expose_headers=["ETag", "Location", "Retry-After"],
        )
    hosts = [h.strip() for h in settings.allowed_hosts.split(",") if h.strip()]
    app.add_middleware(AllowedHosts, hosts=hosts)
    app.add_middleware(StandardHeaders)
    return app
