"""/v1/examples: the shipped example tasks (the web app's designer loads them)."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from service.problems import Problem

router = APIRouter(prefix="/v1/examples", tags=["examples"])


def _examples() -> dict[str, Any]:
    files = resources.files("examples")
    return {
        f.name.removesuffix(".json"): f
        for f in sorted(files.iterdir(), key=lambda f: f.name)
        if f.name.endswith(".json")
    }


@router.get("")
def list_examples() -> list[dict[str, Any]]:
    """The examples: each one's name, trajectories and frame count."""
    out = []
    for name, f in _examples().items():
        task = json.loads(f.read_text(encoding="utf-8"))
        out.append(
            {
                "name": name,
                "trajectories": [t.get("name", "") for t in task["trajectories"]],
                "frames": sum(len(t["frames"]) for t in task["trajectories"]),
                "obstacles": len(task.get("obstacles", [])),
            }
        )
    return out


@router.get("/{name}", responses={404: {"description": "no such example"}})
def get_example(name: str) -> JSONResponse:
    """One example task."""
    examples = _examples()
    if name not in examples:
        raise Problem(404, "Not found", f"no example {name!r} (there are {', '.join(examples)})")
    return JSONResponse(json.loads(examples[name].read_text(encoding="utf-8")))
