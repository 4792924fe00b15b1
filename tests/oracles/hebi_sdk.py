"""Runs HEBI's SDK (hebi-py) on HRDF text; executed by the interpreter of `.venv-hebi`.

hebi-py pins numpy<2, so it lives in a virtual environment of its own
(``scripts/test.sh`` makes it) and the tests talk to it through files:

    .venv-hebi/bin/python tests/oracles/hebi_sdk.py REQUEST.json RESULT.json

A request is ``{"models": [{"hrdf": TEXT, "q": [[rad, ...], ...],
"gravity": [x, y, z]}]}``. The result has, per model, what HEBI's robot model computes:
``masses`` (kg, one per element), ``max_efforts`` (N·m), ``max_speeds`` (rad/s), and per
configuration the ``output``, ``com`` and ``end_effector`` frames (4x4, in the HRDF's
world) and the gravity compensation torques (N·m); ``error`` when the SDK refuses the
file. ``actuator_inertias`` lists the moments of inertia the SDK carries per actuator
type (its robot model gives no inertias; its descriptor table is the one place they are).
This file is standalone: it imports nothing from armsynth.
"""

from __future__ import annotations

import json
import sys
from typing import Any


def _model(spec: dict[str, Any]) -> dict[str, Any]:
    import numpy as np
    from hebi.robot_model import import_from_hrdf_string

    try:
        model = import_from_hrdf_string(spec["hrdf"])
    except Exception as exc:  # the SDK raises bare exceptions; report its words
        return {"error": f"{type(exc).__name__}: {exc}"}
    if model is None:
        return {"error": "import_from_hrdf_string returned None"}
    out: dict[str, Any] = {
        "error": None,
        "dof": int(model.dof_count),
        "masses": [float(m) for m in model.masses],
        "max_efforts": [float(v) for v in model.max_efforts],
        "max_speeds": [float(v) for v in model.max_speeds],
        "base_frame": np.asarray(model.base_frame).tolist(),
        "frames": [],
    }
    gravity = np.asarray(spec.get("gravity", [0.0, 0.0, -9.81]), dtype=np.float64)
    for q in spec.get("q", [[]]):
        positions = np.asarray(q, dtype=np.float64)
        frames = {
            kind: [f.tolist() for f in model.get_forward_kinematics(kind, positions)]
            for kind in ("output", "com", "EndEffector")
        }
        torques = model.get_grav_comp_efforts(positions, gravity) if len(positions) else []
        frames["gravity_torques"] = [float(t) for t in torques]
        out["frames"].append(frames)
    return out


def _actuator_inertias() -> dict[str, list[float]]:
    from hebi._internal import kinematics

    table = getattr(kinematics, "_kinematics__actuators", None) or vars(kinematics).get(
        "__actuators", {}
    )
    return {name: [float(v) for v in desc.moments_of_inertia] for name, desc in table.items()}


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as f:
        request = json.load(f)
    import hebi

    result = {
        "hebi_version": hebi.__version__,
        "models": [_model(m) for m in request["models"]],
        "actuator_inertias": _actuator_inertias(),
    }
    with open(sys.argv[2], "w", encoding="utf-8") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main()
