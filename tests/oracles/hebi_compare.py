"""A catalog against HEBI's SDK: every HEBI part and kit, figure by figure.

``python -m tests.oracles.hebi_compare [CATALOG]`` prints the largest difference of each
figure (output frames and tool points in m, masses in kg, centres of mass in m, peak
torque in N·m, speed in rad/s, inertia in kg·m², gravity torques in N·m) for a catalog
name or directory (default ``hebi-x``); the tests assert each is within 1e-6.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.export.hrdf import HRDF_VERSION, design_to_hrdf, hrdf_element
from core.kinematics.arm import ArmContext, build_arm
from core.kinematics.chain import walk
from core.model.catalog import Catalog, get_catalog
from core.model.design import Design
from core.model.parts import Part, PartKind
from core.model.transforms import pose_matrix, rot_z
from tests.oracles.hebi_runner import run_hebi

Array = NDArray[np.float64]
CONFIGURATIONS = 8  # random joint values per actuator and kit
SEED = 11


@dataclass(frozen=True, slots=True)
class Difference:
    """The largest difference (in the figure's unit) of one figure of one part or kit."""

    subject: str
    figure: str
    value: float


def _frame_gap(a: Array, b: Array) -> float:
    """Largest entry-wise difference of two 4x4 frames (translation in m, rotation unitless)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def _part_hrdf(part: Part) -> str:
    return f'<robot version="{HRDF_VERSION}">\n{hrdf_element(part, 1)}\n</robot>\n'


def _rz4(angle: float) -> Array:
    m = np.eye(4)
    m[:3, :3] = rot_z(angle)
    return m


def _part_output(part: Part, q: float) -> Array:
    """The part's output (or tool point) in its input frame, joint at ``q`` (rad)."""
    if part.tool_pose is not None:
        return pose_matrix(part.tool_pose)
    assert part.output is not None
    if part.actuator is None:
        return pose_matrix(part.output.pose)
    return pose_matrix(part.actuator.joint_pose) @ _rz4(q) @ pose_matrix(part.output.pose)


def part_differences(catalog: Catalog, parts: Sequence[Part] = ()) -> list[Difference]:
    """Every part with an HRDF element (or ``parts``), against HEBI's SDK loading it
    alone."""
    parts = list(parts) or [p for p in catalog if p.hrdf is not None]
    rng = np.random.default_rng(SEED)
    qs = [[float(v)] for v in rng.uniform(-math.pi, math.pi, CONFIGURATIONS)]
    models: list[dict[str, Any]] = [
        {"hrdf": _part_hrdf(p), "q": qs if p.is_actuator else [[]]} for p in parts
    ]
    result = run_hebi(models)
    out: list[Difference] = []
    for part, model, spec in zip(parts, result["models"], models, strict=True):
        if model["error"]:
            raise AssertionError(f"HEBI's SDK refuses {part.id}: {model['error']}")
        last = -1
        output_gap = com_gap = 0.0
        for q, frames in zip(spec["q"], model["frames"], strict=True):
            key = "EndEffector" if part.kind == PartKind.END_EFFECTOR else "output"
            joint = q[0] if q else 0.0
            output_gap = max(output_gap, _frame_gap(frames[key][last], _part_output(part, joint)))
            com = np.asarray(frames["com"][0])
            com_gap = max(
                com_gap,
                float(np.max(np.abs(com[:3, 3] - part.inertial.com_m))),
                float(np.max(np.abs(com[:3, :3] - np.eye(3)))),  # inertia axes: part frame
            )
        out.append(Difference(part.id, "output frame", output_gap))
        out.append(Difference(part.id, "com", com_gap))
        out.append(Difference(part.id, "mass", abs(model["masses"][0] - part.inertial.mass_kg)))
        if part.actuator is not None:
            a = part.actuator
            out.append(
                Difference(part.id, "peak torque", abs(model["max_efforts"][0] - a.peak_torque_nm))
            )
            out.append(
                Difference(part.id, "speed", abs(model["max_speeds"][0] - a.max_speed_rad_s))
            )
            assert part.hrdf is not None
            inertia = result["actuator_inertias"].get(part.hrdf.type)
            if inertia is not None:
                gap = float(np.max(np.abs(np.array(inertia) - part.inertial.inertia_kgm2)))
                out.append(Difference(part.id, "inertia", gap))
    return out


def kit_designs(catalog: Catalog) -> dict[str, Design]:
    """The catalog's kits (``kits/*.json``) as designs."""
    kits = sorted((Path(catalog.directory) / "kits").glob("*.json"))
    return {
        k.stem: Design.from_json({"parts": json.loads(k.read_text())["parts"]}, catalog)
        for k in kits
    }


def _armsynth_frames(design: Design, catalog: Catalog, q: Array) -> dict[str, Any]:
    """Per element after the base: output frames, com positions (world), and gravity
    torques, from Pinocchio and the chain walker."""
    chain = list(zip(design.parts(catalog), design.chain, strict=True))
    arm = build_arm(chain, ArmContext())
    pin.forwardKinematics(arm.model, arm.data, q)
    body = [arm.data.oMi[j].homogeneous for j in range(arm.model.njoints)]
    outputs, coms = [], []
    for placed in walk(chain, np.eye(4))[1:]:
        step, part = placed.step, placed.part
        in_world = body[placed.body] @ step.part_in_body
        if part.tool_pose is not None:
            outputs.append(in_world @ pose_matrix(part.tool_pose))
        else:
            assert step.next_output is not None
            leaves = placed.body + (1 if part.is_actuator else 0)
            outputs.append(body[leaves] @ step.next_output)
        coms.append(in_world[:3, :3] @ np.array(part.inertial.com_m) + in_world[:3, 3])
    gravity = pin.computeGeneralizedGravity(arm.model, arm.data, q)
    return {"outputs": outputs, "coms": coms, "gravity": np.asarray(gravity)}


def kit_differences(catalog: Catalog) -> list[Difference]:
    """Every kit, written as HRDF, against HEBI's SDK at random joint values."""
    kits = kit_designs(catalog)
    rng = np.random.default_rng(SEED)
    models, qs_of = [], {}
    for name, design in kits.items():
        qs = rng.uniform(-math.pi, math.pi, (CONFIGURATIONS, design.dof(catalog)))
        qs_of[name] = qs
        models.append({"hrdf": design_to_hrdf(design, catalog), "q": qs.tolist()})
    result = run_hebi(models)
    out: list[Difference] = []
    for (name, design), model in zip(kits.items(), result["models"], strict=True):
        if model["error"]:
            raise AssertionError(f"HEBI's SDK refuses kit {name}: {model['error']}")
        base = design.parts(catalog)[0]
        assert base.output is not None
        # the HRDF's first element is the base's mount (massless, its output the base's
        # output face: HEBI's base frame is the base part's own, as the URDF's base_link)
        face = pose_matrix(base.output.pose)
        mount = 0 if np.allclose(face, np.eye(4), atol=1e-12) else 1
        masses = [0.0] * mount + [p.inertial.mass_kg for p in design.parts(catalog)[1:]]
        out.append(
            Difference(name, "masses", float(np.max(np.abs(np.array(model["masses"]) - masses))))
        )
        frame_gap = tcp_gap = com_gap = torque_gap = 0.0
        for q, frames in zip(qs_of[name], model["frames"], strict=True):
            ours = _armsynth_frames(design, catalog, q)
            if mount:
                frame_gap = max(frame_gap, _frame_gap(frames["output"][0], face))
                frames = {**frames, "output": frames["output"][1:], "com": frames["com"][1:]}
            for theirs, mine in zip(frames["output"], ours["outputs"], strict=True):
                frame_gap = max(frame_gap, _frame_gap(theirs, mine))
            tcp_gap = max(tcp_gap, _frame_gap(frames["EndEffector"][0], ours["outputs"][-1]))
            for theirs, mine in zip(frames["com"], ours["coms"], strict=True):
                com_gap = max(com_gap, float(np.max(np.abs(np.asarray(theirs)[:3, 3] - mine))))
            torque_gap = max(
                torque_gap,
                float(np.max(np.abs(np.array(frames["gravity_torques"]) - ours["gravity"]))),
            )
        out += [
            Difference(name, "output frames", frame_gap),
            Difference(name, "tcp", tcp_gap),
            Difference(name, "coms", com_gap),
            Difference(name, "gravity torques", torque_gap),
        ]
    return out


def main() -> None:
    catalog = get_catalog(sys.argv[1] if len(sys.argv) > 1 else "hebi-x")
    rows = part_differences(catalog) + kit_differences(catalog)
    worst: dict[str, Difference] = {}
    for row in rows:
        if row.figure not in worst or row.value > worst[row.figure].value:
            worst[row.figure] = row
    print(f"{catalog.name} against HEBI's SDK: largest difference of each figure")
    print(f"{'figure':<16} {'largest':>12}  where")
    for figure, row in worst.items():
        print(f"{figure:<16} {row.value:12.3g}  {row.subject}")


if __name__ == "__main__":
    main()
