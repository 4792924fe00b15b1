"""Request bodies parsed and validated off the event loop.

FastAPI reads a body model's JSON and validates it on the event loop; a job with
megabytes of meshes then holds every other request (`/healthz` among them) for tens of
milliseconds each, and a burst of them for seconds. A route that takes its body through
`parsed_body` gets it read on the loop (bytes only) and decoded and validated in a
worker thread, with the same 422 problems; `document_bodies` puts the model in the
OpenAPI document, as FastAPI would have."""

from __future__ import annotations

import json
import threading
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from fastapi import FastAPI, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError
from starlette.requests import ClientDisconnect

from core.errors import FieldProblem
from service.problems import Problem

Model = TypeVar("Model", bound=BaseModel)
# bodies decoded at once: decoding holds the interpreter's lock for tens of milliseconds
# a body, and the fewer threads contend for it, the sooner the event loop gets it back
DECODERS = threading.BoundedSemaphore(2)
DOCUMENTED: list[type[BaseModel]] = []  # the models `parsed_body` reads, for the schema


def _decode(model: type[Model], raw: bytes) -> Model:
    with DECODERS:
        return _decode_now(model, raw)


def _decode_now(model: type[Model], raw: bytes) -> Model:
    try:
        data = json.loads(raw)  # Python's reader, as FastAPI's: 1e999 and NaN reach the
    except json.JSONDecodeError as exc:  # fields, to be refused there by name
        invalid = [{"type": "json_invalid", "loc": ("body", exc.pos), "msg": exc.msg}]
        raise RequestValidationError(invalid) from None
    except ValueError as exc:  # a number of more digits than Python converts
        problem = FieldProblem("body", f"not readable: {exc}")
        raise Problem(422, "Invalid request", str(problem), [problem]) from None
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors: list[dict[str, Any]] = [dict(e) for e in exc.errors()]
        for e in errors:
            e["loc"] = ("body", *e["loc"])
        raise RequestValidationError(errors) from None


def parsed_body(model: type[Model]) -> Callable[[Request], Awaitable[Model]]:
    """A dependency giving the request's body as ``model``, decoded and validated in a
    worker thread (a 422 problem naming each bad field, as for a body parameter)."""
    DOCUMENTED.append(model)

    async def body(request: Request) -> Model:
        try:
            raw = await request.body()
        except ClientDisconnect:  # gone, or cut off by `service.app.BodyLimit` (408/413)
            raise Problem(400, "Bad request", "the request body did not arrive") from None
        return await run_in_threadpool(_decode, model, raw)

    return body


def request_body(model: type[BaseModel]) -> dict[str, Any]:
    """The ``openapi_extra`` of a route whose body `parsed_body` reads."""
    reference = {"$ref": f"#/components/schemas/{model.__name__}"}
    return {
        "requestBody": {"required": True, "content": {"application/json": {"schema": reference}}}
    }


def document_bodies(app: FastAPI) -> None:
    """Add the models `parsed_body` reads to the app's OpenAPI components."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        schema = generate()
        components = schema.setdefault("components", {}).setdefault("schemas", {})
        for model in DOCUMENTED:
            if model.__name__ in components:
                continue
            found = model.model_json_schema(ref_template="#/components/schemas/{model}")
            for name, definition in found.pop("$defs", {}).items():
                components.setdefault(name, definition)
            components[model.__name__] = found
        return schema

    app.openapi = openapi  # type: ignore[method-assign]
