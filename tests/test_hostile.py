"""Hostile inputs against a real server: every bad number, type or shape is a 422 naming
its field, and the server stays healthy after each."""

from __future__ import annotations

import copy
import json
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.helpers import ROOT
from tests.test_e2e import Service

pytestmark = pytest.mark.slow

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
TASK: dict[str, Any] = {
    **ARC,
    "base": {"xyz": [0, 0, 0], "rpy": [0, 0, 0]},
    "obstacles": [
        {"name": "crate", "box": {"size": [0.2, 0.2, 0.2]}, "pose": {"xyz": [1, 1, 0.1]}},
        {"name": "ball", "sphere": {"radius": 0.05}, "pose": {"xyz": [-1, 1, 0.1]}},
        {"name": "post", "cylinder": {"radius": 0.05, "length": 1}, "pose": {"xyz": [-1, -1, 0]}},
    ],
    "payload": {"mass": 0.1, "com": [0, 0, 0.01]},
    "tolerance": {"position": 0.003, "orientation": 0.05},
}
FRAME = "trajectories.0.frames.0"


class Raw:
    """A JSON token sent as written (1e999, NaN, Infinity: what json.dumps will not)."""

    def __init__(self, token: str) -> None:
        self.token = token


def _set(body: Any, path: str, value: Any) -> Any:
    out = copy.deepcopy(body)
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    here = out
    for k in keys[:-1]:
        here = here[k]
    here[keys[-1]] = value
    return out


def _encode(body: Any) -> bytes:
    tokens: list[str] = []

    def default(o: Any) -> Any:
        if isinstance(o, Raw):
            tokens.append(o.token)
            return f"@@{len(tokens) - 1}@@"
        raise TypeError(o)

    text = json.dumps(body, default=default)
    for i, token in enumerate(tokens):
        text = text.replace(f'"@@{i}@@"', token)
    return text.encode()


NOT_NUMBERS = [("string", "1.5"), ("boolean", True), ("list", [1]), ("object", {"v": 1})]
NOT_FINITE = [("1e999", Raw("1e999")), ("NaN", Raw("NaN")), ("-Infinity", Raw("-Infinity"))]
# numbers in a task, each with a value beyond its bound
TASK_NUMBERS = [
    ("base.xyz.0", 1e308),
    ("base.rpy.2", 1e6),
    (f"{FRAME}.xyz.1", 101.0),
    (f"{FRAME}.quat_xyzw.3", None),
    ("tolerance.position", 5.0),
    ("tolerance.orientation", 4.0),
    ("obstacles.0.box.size.0", 1e300),
    ("obstacles.0.pose.xyz.2", -1e9),
    ("obstacles.1.sphere.radius", -0.1),
    ("obstacles.2.cylinder.length", 0.0),
    ("payload.mass", 1e4),
    ("payload.com.1", 1e200),
    ("trajectories.0.samples", 10**9),
]
CASES: list[tuple[str, str, Any, str]] = []  # (id, route, body, the field named)
for field, beyond in TASK_NUMBERS:
    for name, value in [*NOT_NUMBERS, *NOT_FINITE]:
        if field.endswith("samples") and name in ("1e999", "NaN", "-Infinity"):
            value = 1.5  # samples is a whole number
        CASES.append((f"{field}={name}", "/v1/jobs", {"task": _set(TASK, field, value)}, field))
    if beyond is not None:
        CASES.append((f"{field}=beyond", "/v1/jobs", {"task": _set(TASK, field, beyond)}, field))
for field, beyond in (("options.time_limit", 1e9), ("options.epsilon", 11.0), ("options.seed", -1)):
    for name, value in [*NOT_NUMBERS, ("1e999", Raw("1e999")), ("beyond", beyond)]:
        body = {"task": TASK, "options": {field.split(".")[1]: value}}
        CASES.append((f"{field}={name}", "/v1/jobs", body, field))
for name, value in [*NOT_NUMBERS, *NOT_FINITE, ("beyond", 1e12)]:
    body = {"task": _set(TASK, "objective", {"X5-1": value})}
    CASES.append((f"objective weight={name}", "/v1/jobs", body, "objective.X5-1"))
EVALUATION: dict[str, Any] = {"design": {"parts": ["base-plate", "X5-1", "flange"]}, "task": TASK}
for name, value in [("number", 5), ("string", "X5-1"), ("object", {"part": "X5-1"})]:
    body = _set(EVALUATION, "design.parts", value)
    CASES.append((f"design.parts={name}", "/v1/evaluations", body, "design.parts"))
for name, value in [*NOT_NUMBERS, ("1e999", Raw("1e999")), ("beyond", 1e6)]:
    body = _set(EVALUATION, "design.parts.1", {"part": "X5-1", "orientation_deg": value})
    field = "design.parts.1.orientation_deg"
    CASES.append((f"orientation_deg={name}", "/v1/evaluations", body, field))
CASES += [
    ("unknown task field", "/v1/jobs", {"task": {**TASK, "colour": "red"}}, "task.colour"),
    ("name too long", "/v1/jobs", {"task": {**TASK, "name": "x" * 101}}, "task.name"),
    ("no trajectories", "/v1/jobs", {"task": {**TASK, "trajectories": []}}, "task.trajectories"),
    (
        "obstacle of two shapes",
        "/v1/jobs",
        {"task": _set(TASK, "obstacles.0.sphere", {"radius": 0.1})},
        "task.obstacles.0",
    ),
    ("frame is a list", "/v1/jobs", {"task": _set(TASK, FRAME, [0, 0, 0])}, f"task.{FRAME}"),
    ("xyz of two", "/v1/jobs", {"task": _set(TASK, f"{FRAME}.xyz", [0, 0])}, f"task.{FRAME}.xyz.2"),
    # names go into package.xml, the URDF and CSV files: no control character
    ("task name with a NUL", "/v1/jobs", {"task": {**TASK, "name": "a\x00b"}}, "task.name"),
    (
        "trajectory name with a newline",
        "/v1/jobs",
        {"task": _set(TASK, "trajectories.0.name", "seam\nx")},
        "task.trajectories.0.name",
    ),
    (
        "obstacle name with an escape",
        "/v1/jobs",
        {"task": _set(TASK, "obstacles.0.name", "crate\x1b[31m")},
        "task.obstacles.0.name",
    ),
    (
        "objective weighing a part the catalog lacks",
        "/v1/jobs",
        {"task": _set(TASK, "objective", {"X5-1": 2.0, "no-such-part": 2.0})},
        "task.objective.no-such-part",
    ),
    (
        "a number of 5,000 digits",
        "/v1/jobs",
        {"task": _set(TASK, "tolerance.position", Raw("1" + "0" * 5000))},
        "body",
    ),
]


def _post(url: str, body: Any) -> tuple[int, Any]:
    req = urllib.request.Request(
        url, data=_encode(body), method="POST", headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        assert err.headers["content-type"] == "application/problem+json"
        return err.code, json.loads(err.read())


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    s = Service(Path(tmp_path_factory.mktemp("hostile")) / "data")
    try:
        yield s
    finally:
        s.stop()


def test_the_suite_has_at_least_a_hundred_cases() -> None:
    """The issue asks for 100 hostile inputs or more; each id is distinct."""
    assert len(CASES) >= 100 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize(
    ("route", "body", "field"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_a_hostile_input_is_a_422_naming_its_field(
    server: Service, route: str, body: Any, field: str
) -> None:
    """The answer is 422 problem+json with the field named; /healthz still answers 200."""
    status, problem = _post(server.url + route, body)
    named = [e["field"] for e in problem.get("errors", [])]
    in_task = route == "/v1/jobs" and not field.startswith(("options.", "task.", "body"))
    expected = f"task.{field}" if in_task else field
    assert (status, expected in named) == (422, True), (status, named)
    with urllib.request.urlopen(server.url + "/healthz", timeout=5) as r:
        assert r.status == 200
