"""Any task the validator accepts gets a verdict, never an internal error: hypothesis
draws tasks over the task format (poses, samples, times, speeds, tolerances, free
axes, obstacles of every shape, meshes among them, payloads, objectives), and each
accepted one is evaluated with a hand-made design (timing, torques and the simulated
run included) and, one in ten, searched for a design with a short time limit."""

from __future__ import annotations

import base64
import math
import struct
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from core.errors import InvalidInput
from core.evaluation.solve import evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.task import parse_task
from core.search import SearchOptions, SearchStatus, search

pytestmark = pytest.mark.slow  # 200 examples

END_EFFECTORS = ("welding-torch", "gripper", "flange")
DESIGNS = {  # a design a few joints long per end effector, to evaluate on every task
    ee: Design.of(["base-plate", "X5-4", "link-250-90", "X5-4", "link-325-180", "X5-1", ee])
    for ee in END_EFFECTORS
}

coordinate = st.floats(-1.5, 1.5, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
xyz = st.lists(coordinate, min_size=3, max_size=3)


@st.composite
def poses(draw: st.DrawFn) -> dict[str, Any]:
    pose: dict[str, Any] = {"xyz": draw(xyz)}
    rotation = draw(st.sampled_from(["none", "rpy", "quat"]))
    if rotation == "rpy":
        pose["rpy"] = draw(st.lists(angle, min_size=3, max_size=3))
    elif rotation == "quat":
        q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
        if np.linalg.norm(q) > 1e-3:
            pose["quat_xyzw"] = (q / np.linalg.norm(q)).tolist()
    return pose


@st.composite
def trajectories(draw: st.DrawFn, name: str) -> dict[str, Any]:
    frames = draw(st.lists(poses(), min_size=1, max_size=4))
    out: dict[str, Any] = {"name": name, "frames": frames}
    timing = draw(st.sampled_from(["free", "times", "duration", "speed"]))
    if timing == "times":
        steps = draw(st.lists(st.floats(0.0, 3.0), min_size=len(frames), max_size=len(frames)))
        for frame, t in zip(frames, np.cumsum(steps), strict=True):
            frame["t"] = float(t)
    elif timing == "duration":
        out["duration_s"] = draw(st.floats(0.01, 20.0))
    elif timing == "speed":
        out["max_tcp_speed_m_s"] = draw(st.floats(0.001, 2.0))
        if draw(st.booleans()):
            out["max_tcp_acceleration_m_s2"] = draw(st.floats(0.01, 20.0))
    if len(frames) >= 2 and draw(st.booleans()):
        out["samples"] = draw(st.integers(2, 40))
    return out


def _stl(triangles: np.ndarray) -> str:
    records = np.zeros(len(triangles), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = triangles
    stl = bytes(80) + struct.pack("<I", len(triangles)) + records.tobytes()
    return base64.b64encode(stl).decode()


@st.composite
def obstacles(draw: st.DrawFn, name: str) -> dict[str, Any]:
    shape = draw(st.sampled_from(["box", "sphere", "cylinder", "mesh"]))
    size = st.floats(0.001, 2.0)
    out: dict[str, Any] = {"name": name, "pose": draw(poses())}
    if shape == "box":
        out["box"] = {"size": draw(st.lists(size, min_size=3, max_size=3))}
    elif shape == "sphere":
        out["sphere"] = {"radius": draw(size)}
    elif shape == "cylinder":
        out["cylinder"] = {"radius": draw(size), "length": draw(size)}
    else:  # a few triangles, degenerate ones among them
        count = draw(st.integers(1, 6))
        points = draw(st.lists(st.floats(-0.5, 0.5), min_size=9 * count, max_size=9 * count))
        mesh = {"stl_base64": _stl(np.array(points).reshape(count, 3, 3))}
        if draw(st.booleans()):
            mesh["scale"] = draw(st.floats(0.001, 1000.0))
        out["mesh"] = mesh
    return out


@st.composite
def tasks(draw: st.DrawFn) -> dict[str, Any]:
    count = draw(st.integers(1, 2))
    task: dict[str, Any] = {
        "name": "drawn",
        "base": draw(poses()),
        "end_effector": draw(st.sampled_from(END_EFFECTORS)),
        "trajectories": [draw(trajectories(f"t{k}")) for k in range(count)],
        "tolerance": {
            "position": draw(st.floats(1e-5, 0.2)),
            "orientation": draw(st.floats(1e-4, 3.0)),
        },
        "obstacles": [draw(obstacles(f"o{k}")) for k in range(draw(st.integers(0, 3)))],
        "payload": {
            "mass": draw(st.floats(0.0, 5.0)),
            "com": draw(st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3)),
        },
        "objective": draw(st.sampled_from(["count", "price", "mass", {"X5-1": 2.0}])),
    }
    if draw(st.booleans()):
        task["tolerance"]["free_axis"] = draw(st.sampled_from(["x", "y", "z"]))
    if draw(st.integers(0, 3)) == 0:
        task["cycle_time_s"] = draw(st.floats(0.01, 60.0))
    if draw(st.integers(0, 3)) == 0:
        task["clearance_m"] = draw(st.floats(0.0, 0.1))
    return task


@settings(
    max_examples=200,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(raw=tasks(), searched=st.integers(0, 9))
def test_an_accepted_task_gets_a_verdict_never_an_internal_error(
    hebi: Catalog, raw: dict[str, Any], searched: int
) -> None:
    try:
        prepared = prepare(parse_task(raw), hebi)
    except InvalidInput as refused:  # the validator's answer: fields named
        assert refused.problems and all(p.field for p in refused.problems)
        event("refused")
        return
    event("accepted")
    evaluation = evaluate(DESIGNS[raw["end_effector"]], prepared)
    assert evaluation.ok or evaluation.reasons
    if searched == 0:
        result = search(prepared, hebi, SearchOptions(time_limit_s=0.3))
        assert result.status in (SearchStatus.OPTIMAL, SearchStatus.FOUND, SearchStatus.NOT_FOUND)
        if result.design is None:
            assert result.message.startswith("no design found")
        else:
            assert result.evaluation is not None
