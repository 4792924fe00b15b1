"""The web app: ``/`` serves its page, ``/web/…`` its modules and the vendored libraries
(``service/web/vendor``, from ``scripts/vendor_web.py``), all from this origin. The page
and its files carry a Content-Security-Policy that lets them load and connect to this
origin only (and blob: URLs the viewer makes for downloads)."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse
from starlette.staticfiles import StaticFiles
from starlette.types import Receive, Scope, Send

WEB = Path(__file__).resolve().parent.parent / "web"
POLICY = (
    "default-src 'self'; img-src 'self' data: blob:; connect-src 'self' blob:; "
    "style-src 'self' 'unsafe-inline'; script-src 'self'; object-src 'none'; "
    "base-uri 'self'; frame-ancestors 'none'; form-action 'self'"
)
HEADERS = {"Content-Security-Policy": POLICY}  # (nosniff and no-referrer: on every answer)
# ReDoc runs its search in a worker it makes from a blob: (local; nothing else changes)
REDOC_HEADERS = {"Content-Security-Policy": POLICY + "; worker-src 'self' blob:"}

router = APIRouter(include_in_schema=False)


@router.get("/")
def index() -> FileResponse:
    """The web app's page (every view is a route of its own after ``#``)."""
    return FileResponse(WEB / "index.html", media_type="text/html", headers=HEADERS)


@router.get("/docs")
def docs() -> FileResponse:
    """The interactive API documentation: Swagger UI, vendored (nothing from elsewhere),
    under the same policy as the web app."""
    return FileResponse(WEB / "docs.html", media_type="text/html", headers=HEADERS)


@router.get("/redoc")
def redoc() -> FileResponse:
    """The API reference: ReDoc, vendored, under the same policy as the web app."""
    return FileResponse(WEB / "redoc.html", media_type="text/html", headers=REDOC_HEADERS)


class WebFiles(StaticFiles):
    """The app's static files, with the page's security headers."""

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        async def with_headers(message: dict) -> None:  # type: ignore[type-arg]
            if message["type"] == "http.response.start":
                message["headers"] = list(message.get("headers", [])) + [
                    (k.lower().encode(), v.encode()) for k, v in HEADERS.items()
                ]
            await send(message)

        await super().__call__(scope, receive, with_headers)  # type: ignore[arg-type]


def web_files() -> WebFiles:
    return WebFiles(directory=WEB)
