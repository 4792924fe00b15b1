"""RFC 9457 problem details for every error the API returns."""

from __future__ import annotations

import errno
import logging
import re
import uuid
from collections.abc import Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.exc import TimeoutError as SQLAlchemyTimeout
from starlette.exceptions import HTTPException as StarletteHTTPException

from core.errors import ArmsynthError, FieldProblem, InvalidInput, UnknownCatalog
from core.model.task import validation_problems

log = logging.getLogger(__name__)
MEDIA_TYPE = "application/problem+json"


PROBLEM_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["type", "title", "status", "detail", "instance"],
    "properties": {
        "type": {"type": "string"},
        "title": {"type": "string"},
        "status": {"type": "integer"},
        "detail": {"type": "string"},
        "instance": {"type": "string"},
        "errors": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["field", "problem"],
                "properties": {"field": {"type": "string"}, "problem": {"type": "string"}},
            },
        },
    },
}
WHY = {
    400: "the Host header is not one this server answers to",
    401: "no API key, or not a valid one",
    404: "no such resource (or another tenant's)",
    405: "the method is not served at this path (Allow lists those that are)",
    408: "the request body stopped coming",
    409: "the job is not in a state that allows it",
    413: "the request body is too large",
    415: "the body is not JSON by its Content-Type",
    422: "invalid input: each field at fault is named",
    429: "over a quota or the request rate (Retry-After)",
    503: "busy or not ready: the database, the disk or a pool (Retry-After)",
}


def problem_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI responses for these status codes, each an RFC 9457 problem."""
    return {
        code: {
            "description": WHY[code],
            "content": {MEDIA_TYPE: {"schema": PROBLEM_SCHEMA}},
        }
        for code in codes
    }


class Problem(Exception):
    """An error answer: HTTP status, a title, a detail, optional field problems."""

    def __init__(
        self,
        status: int,
        title: str,
        detail: str = "",
        errors: Sequence[FieldProblem] = (),
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(detail or title)
        self.status, self.title, self.detail = status, title, detail
        self.errors = tuple(errors)
        self.headers = headers or {}


def problem_response(
    status: int,
    title: str,
    detail: str,
    instance: str,
    errors: Sequence[FieldProblem] = (),
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    body: dict[str, Any] = {
        "type": "about:blank",
        "title": title,
        "status": status,
        "detail": detail,
        "instance": instance,
    }
    if errors:
        body["errors"] = [{"field": e.field, "problem": e.problem} for e in errors]
    return JSONResponse(body, status_code=status, media_type=MEDIA_TYPE, headers=headers)


def _invalid(problems: Sequence[FieldProblem], request: Request) -> JSONResponse:
    detail = "; ".join(str(p) for p in problems[:5])
    if len(problems) > 5:
        detail += f"; and {len(problems) - 5} more"
    return problem_response(422, "Invalid request", detail, request.url.path, problems)


def _allowed(request: Request) -> str:
    """Every method the API serves at the request's path, from its OpenAPI paths
    (Starlette's 405 names only the first matching route's)."""
    methods: set[str] = set()
    for template, operations in request.app.openapi().get("paths", {}).items():
        pattern = "^" + re.sub(r"\\\{[^/]+?\\\}", "[^/]+", re.escape(template)) + "$"
        if re.match(pattern, request.url.path):
            methods |= {m.upper() for m in operations if m != "parameters"}
    return ", ".join(sorted(methods))


# SQLSTATE classes and codes of errors that pass: a connection lost (08), a server
# shutting down or a statement or lock timeout (57P01-57P05, 57014, 55P03), a session
# the server ended idle in its transaction (25P03), a serialisation failure or deadlock
# (40001, 40P01)
TRANSIENT_SQLSTATES = ("08", "57P", "57014", "55P03", "25P03", "40001", "40P01")


def transient(exc: Exception) -> bool:
    """Whether a database error passes if the client retries: the database locked,
    unreachable or restarting, a pool with no connection free, a session it ended."""
    if isinstance(exc, SQLAlchemyTimeout | OperationalError):
        return True
    if isinstance(exc, DBAPIError):
        state = str(getattr(exc.orig, "sqlstate", "") or "")
        return exc.connection_invalidated or state.startswith(TRANSIENT_SQLSTATES)
    return False


def _failed(request: Request) -> JSONResponse:
    """A 500 for an error nobody foresaw: the client gets an opaque reference, the log
    the traceback under it (call it while the exception is being handled)."""
    reference = uuid.uuid4().hex[:12]
    log.exception(
        "internal error (reference %s)",
        reference,
        extra={"action": "internal_error", "reference": reference},
    )
    return problem_response(
        500,
        "Internal error",
        f"the server failed (reference {reference} in its log)",
        request.url.path,
    )


async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    """Starlette's and FastAPI's own errors (404, 405, 413, a body it could not read) as
    problems."""
    if exc.status_code == 400 and isinstance(exc.__cause__, ValueError):
        # a body FastAPI could not read as JSON for another reason than its syntax (a
        # number of more digits than Python converts): the reason, on "body"
        return _invalid([FieldProblem("body", f"not readable: {exc.__cause__}")], request)
    title = {404: "Not found", 405: "Method not allowed", 413: "Request too large"}.get(
        exc.status_code, "Error"
    )
    headers = dict(exc.headers) if exc.headers else None
    if exc.status_code == 405:
        headers = {**(headers or {}), "Allow": _allowed(request)}
    return problem_response(
        exc.status_code, title, str(exc.detail), request.url.path, headers=headers
    )


def install(app: FastAPI) -> None:
    """Register the handlers that turn every error into problem+json."""

    @app.exception_handler(Problem)
    async def _problem(request: Request, exc: Problem) -> JSONResponse:
        return problem_response(
            exc.status, exc.title, exc.detail, request.url.path, exc.errors, exc.headers
        )

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = []
        for e in exc.errors():
            loc = tuple(e.get("loc", ()))
            if loc and loc[0] in ("body", "query", "path", "header"):
                loc = loc[1:]
            errors.append({**e, "loc": loc})
        return _invalid(validation_problems(errors), request)

    @app.exception_handler(UnknownCatalog)
    async def _catalog(request: Request, exc: UnknownCatalog) -> JSONResponse:
        return _invalid([FieldProblem("catalog", str(exc))], request)

    @app.exception_handler(InvalidInput)
    async def _input(request: Request, exc: InvalidInput) -> JSONResponse:
        prefix = {"task": "task.", "design": "design."}.get(exc.what, "")
        return _invalid(
            [
                FieldProblem(prefix + p.field if p.field else exc.what, p.problem)
                for p in exc.problems
            ],
            request,
        )

    @app.exception_handler(ArmsynthError)
    async def _engine(request: Request, exc: ArmsynthError) -> JSONResponse:
        return problem_response(422, "Invalid request", str(exc), request.url.path)

    app.add_exception_handler(StarletteHTTPException, _http)  # type: ignore[arg-type]

    @app.exception_handler(DBAPIError)
    @app.exception_handler(SQLAlchemyTimeout)
    async def _busy(request: Request, exc: Exception) -> JSONResponse:
        if not transient(exc):
            return _failed(request)
        log.warning("database busy: %s", type(exc).__name__, extra={"action": "db_busy"})
        return problem_response(
            503,
            "Service busy",
            "the database is locked or unavailable; try again shortly",
            request.url.path,
            headers={"Retry-After": "5"},
        )

    @app.exception_handler(OSError)
    async def _disk(request: Request, exc: OSError) -> JSONResponse:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            return problem_response(
                503,
                "Disk full",
                "the server's disk is full",
                request.url.path,
                headers={"Retry-After": "60"},
            )
        return _failed(request)

    @app.exception_handler(Exception)
    async def _internal(request: Request, exc: Exception) -> JSONResponse:
        return _failed(request)
