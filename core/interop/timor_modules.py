"""Timor's module databases (``modules.json``, the format of timor-python and CoBRA) as
armsynth catalogs.

A Timor module is bodies joined by joints, with connectors (a pose on a body, a gender,
a type and a size). Two connectors join when type and size agree and the genders are
male and female; their frames then face each other: the child's connector frame is the
parent's turned by π about x. armsynth's parts join output to input with the frames
coinciding, so a part's frame is its input connector's turned by π about x, and its
output is the male connector's frame as it stands.

A module becomes one part per body, in the order of its joint chain from the female
(proximal) connector to the male (distal) one:

- the first body is the part of the module's id, its price the module's cost; a body
  before a joint is an actuator part (the joint at its frame in the body, turning about
  its z, as Timor's revolute joints do), carrying that body's mass on the parent side;
- each later body is a part ``<id>.<k>`` whose input is the joint's moving frame, an
  interface of its own (``timor-joint:<id>.<k>``) that no other part has, so the
  module's bodies always follow each other; its price is 0.

The module with a ``base`` connector is a base part; a module whose male connector is
of type ``eef`` is an end effector, its tool point that connector's frame (Timor's tcp).

A database that ignores contacts between bodies one joint apart (``ignore_collisions``
``rigid_via_joint``, as IMPROV does) becomes a catalog with ``self_contact_joints`` 2;
otherwise armsynth's rule holds (parts next to each other, and parts on one body, never
count), which is Timor's ``via_joint``.

What armsynth cannot express is refused, naming the module and the field: prismatic,
passive or fixed joints, branching modules (more than two connectors), hermaphroditic
connectors (which end faces the base is not said), non-uniform mesh scales, meshes
other than STL and VRML face sets.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.errors import FieldProblem, InvalidInput
from core.model.stl import parse_stl, write_stl
from core.model.transforms import Matrix, matrix_to_quat

FLIP_X = np.diag([1.0, -1.0, -1.0, 1.0])  # π about x: how two joined connectors face
PRIVATE = "timor-joint"  # the interface type between the bodies of one module


class TimorUnsupported(InvalidInput):
    """A Timor module database, or a part of it, that armsynth cannot express; each
    problem names the module and its field."""

    def __init__(self, problems: Sequence[FieldProblem]) -> None:
        super().__init__("Timor module database", problems)


@dataclass(frozen=True, slots=True)
class ConvertedCatalog:
    """A converted module database: the catalog's directory, for each module id the ids
    of the parts it became (in chain order), and why the modules left out were (when
    asked to skip what cannot be expressed)."""

    directory: Path
    parts_of: Mapping[str, tuple[str, ...]]
    skipped: tuple[FieldProblem, ...] = ()

    def chain(self, module_ids: Sequence[str]) -> list[str]:
        """The part ids of a serial assembly of modules, base first."""
        return [pid for m in module_ids for pid in self.parts_of[m]]


def timor_matrix(value: Any, where: str) -> Matrix:
    """A Timor pose (4x4 rows) as a matrix; `TimorUnsupported` naming ``where`` otherwise."""
    m = np.asarray(value, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise TimorUnsupported([FieldProblem(where, "not a 4x4 homogeneous transformation")])
    return m


def armsynth_pose(m: Matrix) -> dict[str, Any]:
    """A 4x4 matrix as armsynth's pose JSON (xyz, quat_xyzw)."""
    x, y, z, w = matrix_to_quat(m[:3, :3])
    return {"xyz": [float(v) for v in m[:3, 3]], "quat_xyzw": [x, y, z, w]}


def _interface(connector: Mapping[str, Any]) -> str:
    size = connector.get("size") or []
    sizes = size if isinstance(size, list) else [size]
    return "-".join([str(connector.get("type", "")), *(f"{float(s):g}" for s in sizes)])


def read_vrml_triangles(text: str) -> NDArray[np.float64]:
    """The triangles (n, 3, 3) of a VRML 2.0 file's indexed face sets (faces as fans)."""
    triangles: list[NDArray[np.float64]] = []
    for block in re.finditer(
        r"point\s*\[(?P<points>[^\]]*)\].*?coordIndex\s*\[(?P<index>[^\]]*)\]", text, re.S
    ):
        points = np.array(
            [float(v) for v in block["points"].replace(",", " ").split()], dtype=float
        ).reshape(-1, 3)
        face: list[int] = []
        for raw in block["index"].replace(",", " ").split():
            i = int(raw)
            if i >= 0:
                face.append(i)
                continue
            triangles.extend(points[[face[0], a, b]] for a, b in itertools.pairwise(face[1:]))
            face = []
    if not triangles:
        raise ValueError("no indexed face set in the VRML file")
    return np.array(triangles)


def mesh_triangles(path: Path) -> NDArray[np.float64]:
    """The triangles of a mesh file Timor names: STL, or VRML (``.wrl``) face sets."""
    data = path.read_bytes()
    if path.suffix.lower() == ".wrl":
        return read_vrml_triangles(data.decode("utf-8"))
    return parse_stl(data)


class _Converter:
    def __init__(self, source_dir: Path, out_dir: Path) -> None:
        self.source_dir, self.out_dir = source_dir, out_dir
        self.problems: list[FieldProblem] = []
        self.meshes: dict[Path, str] = {}  # a source mesh: its file in the catalog
        self.files: dict[str, bytes] = {}  # the catalog's mesh files, written at the end

    def geometry(self, body: Mapping[str, Any], body_in_part: Matrix, where: str) -> list[Any]:
        out = []
        shapes = body.get("collision") or []
        for n, g in enumerate(shapes if isinstance(shapes, list) else [shapes]):
            at = f"{where}.collision.{n}"
            pose = armsynth_pose(
                body_in_part @ timor_matrix(g.get("pose", np.eye(4)), f"{at}.pose")
            )
            p = g.get("parameters", {})
            kind = g.get("type")
            if kind == "box":
                out.append({"box": {"size": [p["x"], p["y"], p["z"]]}, "pose": pose})
            elif kind == "cylinder":
                out.append({"cylinder": {"radius": p["r"], "length": p["z"]}, "pose": pose})
            elif kind == "sphere":
                out.append({"sphere": {"radius": p["r"]}, "pose": pose})
            elif kind == "mesh":
                mesh = self.mesh(p, at)
                if mesh is not None:
                    out.append({"mesh": mesh, "pose": pose})
            else:
                self.problems.append(FieldProblem(f"{at}.type", f"{kind!r}: not a shape we have"))
        return out

    def mesh(self, parameters: Mapping[str, Any], where: str) -> dict[str, Any] | None:
        scale = parameters.get("scale", 1.0)
        scales = scale if isinstance(scale, list) else [scale] * 3
        if not all(math.isclose(float(s), float(scales[0])) for s in scales):
            why = f"the scale {scales} is not uniform: armsynth's meshes scale alike on every axis"
            self.problems.append(FieldProblem(f"{where}.parameters.scale", why))
            return None
        source = (self.source_dir / str(parameters["file"]).removeprefix("package://")).resolve()
        if source not in self.meshes:
            try:
                tris = mesh_triangles(source)
            except (OSError, ValueError, UnicodeDecodeError) as exc:
                why = f"cannot read {parameters['file']!r} as STL or VRML: {exc}"
                self.problems.append(FieldProblem(f"{where}.parameters.file", why))
                return None
            name = f"meshes/{len(self.meshes)}-{re.sub(r'[^A-Za-z0-9_.-]', '_', source.name)}"
            if not name.endswith(".stl"):
                name += ".stl"
            self.files[name] = write_stl(tris)
            self.meshes[source] = name
        return {"file": self.meshes[source], "scale": float(scales[0])}

    def module(self, module: Mapping[str, Any], index: int) -> list[dict[str, Any]]:
        header = module.get("header", {})
        module_id = str(header.get("ID", ""))
        where = f"modules.{index}({module_id})"
        bodies = {str(b["ID"]): b for b in module.get("bodies", [])}
        joints = list(module.get("joints", []))
        connectors = [(bid, c) for bid, b in bodies.items() for c in b.get("connectors", [])]
        problems = len(self.problems)
        for n, j in enumerate(joints):
            if j.get("type") != "revolute":
                why = f"a {j.get('type')} joint: armsynth's actuators are revolute"
                self.problems.append(FieldProblem(f"{where}.joints.{n}.type", why))
            elif j.get("passive"):
                why = "a passive joint: armsynth's joints are driven"
                self.problems.append(FieldProblem(f"{where}.joints.{n}.passive", why))
        if len(connectors) != 2:
            why = f"{len(connectors)} connectors: armsynth's parts have an input and an output"
            self.problems.append(FieldProblem(f"{where}.bodies", why))
        genders = sorted(str(c.get("gender")) for _, c in connectors)
        is_base = any(c.get("type") == "base" for _, c in connectors)
        if len(connectors) == 2 and genders != ["f", "m"]:
            why = f"connectors of genders {genders}: which end faces the base is not said"
            self.problems.append(FieldProblem(f"{where}.bodies.connectors.gender", why))
        if len(self.problems) > problems:
            return []
        (in_body, c_in), (out_body, c_out) = sorted(connectors, key=lambda bc: bc[1]["gender"])
        chain = self._chain(in_body, out_body, joints, where)
        if chain is None:
            return []
        return self._parts(module_id, header, bodies, chain, (c_in, c_out), is_base, where)

    def _chain(
        self, first: str, last: str, joints: list[Mapping[str, Any]], where: str
    ) -> list[tuple[str, Mapping[str, Any] | None]] | None:
        """The module's bodies from ``first`` to ``last``, each with the joint after it."""
        after = {str(j["parent"]): j for j in joints}
        out: list[tuple[str, Mapping[str, Any] | None]] = []
        body = first
        while body != last:
            joint = after.get(body)
            if joint is None or len(out) > len(joints):
                why = "the joints do not lead from the female connector's body to the male's"
                self.problems.append(FieldProblem(f"{where}.joints", why))
                return None
            out.append((body, joint))
            body = str(joint["child"])
        if len(out) != len(joints):
            self.problems.append(FieldProblem(f"{where}.joints", "joints off the chain"))
            return None
        return [*out, (last, None)]

    def _parts(
        self,
        module_id: str,
        header: Mapping[str, Any],
        bodies: Mapping[str, Mapping[str, Any]],
        chain: list[tuple[str, Mapping[str, Any] | None]],
        ends: tuple[Mapping[str, Any], Mapping[str, Any]],
        is_base: bool,
        where: str,
    ) -> list[dict[str, Any]]:
        c_in, c_out = ends
        parts = []
        body_in_part: Matrix = np.asarray(
            np.linalg.inv(timor_matrix(c_in["pose"], f"{where}.connectors.pose") @ FLIP_X),
            np.float64,
        )
        for k, (body_id, joint) in enumerate(chain):
            body = bodies[body_id]
            at = f"{where}.bodies.{body_id}"
            part_id = module_id if k == 0 else f"{module_id}.{k + 1}"
            part: dict[str, Any] = {
                "id": part_id,
                "name": str(header.get("name", module_id)) + ("" if k == 0 else f" ({k + 1})"),
                "price": float(header.get("cost", 0.0)) if k == 0 else 0.0,
                **_inertial(body, body_in_part),
                "geometry": self.geometry(body, body_in_part, at),
            }
            if k == 0:
                if not is_base:
                    part["input"] = {"type": _interface(c_in), "polarity": "f"}
            else:
                part["input"] = {"type": f"{PRIVATE}:{part_id}", "polarity": "f"}
            if joint is not None:
                j_at = f"{where}.joints.{joint['ID']}"
                joint_in_part = body_in_part @ timor_matrix(
                    joint["poseParent"], f"{j_at}.poseParent"
                )
                part["kind"] = "actuator"
                part["actuator"] = _actuator(joint, joint_in_part)
                for rating in ("peak_torque_nm", "max_speed_rad_s"):
                    if not math.isfinite(part["actuator"][rating]):
                        why = "no finite limit: armsynth rates each actuator's torque and speed"
                        field = "peakTorque" if rating == "peak_torque_nm" else "velocity"
                        self.problems.append(FieldProblem(f"{j_at}.limits.{field}", why))
                next_id = f"{module_id}.{k + 2}"
                part["output"] = {"type": f"{PRIVATE}:{next_id}", "polarity": "m"}
                body_in_part = timor_matrix(joint["poseChild"], f"{j_at}.poseChild")
            else:
                out_in_part = body_in_part @ timor_matrix(c_out["pose"], f"{where}.connectors.pose")
                if c_out.get("type") == "eef":
                    part["kind"] = "end_effector"
                    part["tool_pose"] = armsynth_pose(out_in_part)
                else:
                    part["kind"] = "base" if is_base and k == 0 else "link"
                    part["output"] = {
                        "type": _interface(c_out),
                        "polarity": "m",
                        "pose": armsynth_pose(out_in_part),
                    }
            if is_base and k == 0 and part["kind"] != "base":
                why = "a base module with a joint: armsynth's bases are rigid"
                self.problems.append(FieldProblem(f"{where}.joints", why))
            parts.append(part)
        return parts


def _inertial(body: Mapping[str, Any], body_in_part: Matrix) -> dict[str, Any]:
    rotation = body_in_part[:3, :3]
    com = body_in_part[:3, :3] @ np.asarray(body["r_com"], float) + body_in_part[:3, 3]
    tensor = rotation @ np.asarray(body["inertia"], float) @ rotation.T
    return {
        "mass_kg": float(body["mass"]),
        "com_m": [float(v) for v in com],
        "inertia_kgm2": {
            "ixx": max(0.0, float(tensor[0, 0])),
            "iyy": max(0.0, float(tensor[1, 1])),
            "izz": max(0.0, float(tensor[2, 2])),
            "ixy": float(tensor[0, 1]),
            "ixz": float(tensor[0, 2]),
            "iyz": float(tensor[1, 2]),
        },
    }


def _actuator(joint: Mapping[str, Any], joint_in_part: Matrix) -> dict[str, Any]:
    limits = joint.get("limits", {})
    lower = float(limits.get("positionLower", -math.inf))
    upper = float(limits.get("positionUpper", math.inf))
    torque = float(limits.get("peakTorque", math.inf))
    speed = float(limits.get("velocity", math.inf))
    out: dict[str, Any] = {
        "joint_pose": armsynth_pose(joint_in_part),
        # Timor gives one torque limit: it is both the peak and the continuous rating
        "peak_torque_nm": torque,
        "continuous_torque_nm": torque,
        "max_speed_rad_s": speed,
    }
    if math.isfinite(lower) and math.isfinite(upper):
        out["position_limits_rad"] = [lower, upper]
    if joint.get("gearRatio") is not None:
        out["gear_ratio"] = float(joint["gearRatio"])
    if joint.get("motorInertia") is not None:
        out["rotor_inertia_kgm2"] = float(joint["motorInertia"])
    return out


def convert_modules(
    modules_json: str | Path,
    out_dir: str | Path,
    name: str | None = None,
    skip_unsupported: bool = False,
) -> ConvertedCatalog:
    """Write the catalog of a Timor module database (``modules_json``; meshes relative
    to its directory) into ``out_dir`` (created; it must not hold a catalog already).
    `TimorUnsupported` lists every module and field armsynth cannot express, and then
    nothing is written; with ``skip_unsupported`` those modules are left out instead
    (`ConvertedCatalog.skipped` says why). A field Timor's format requires that is
    missing is named too."""
    source = Path(modules_json)
    try:
        data = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TimorUnsupported([FieldProblem(source.name, f"cannot read JSON: {exc}")]) from None
    modules = data.get("modules") if isinstance(data, dict) else data
    if not isinstance(modules, list):
        raise TimorUnsupported([FieldProblem("modules", "a module database lists modules")])
    out = Path(out_dir)
    if (out / "catalog.json").exists():
        why = "holds a catalog already: convert into a new directory"
        raise TimorUnsupported([FieldProblem(str(out), why)])
    converter = _Converter(source.parent, out)
    parts: list[dict[str, Any]] = []
    parts_of: dict[str, tuple[str, ...]] = {}
    skipped: list[FieldProblem] = []
    for index, module in enumerate(modules):
        before = len(converter.problems)
        try:
            converted = converter.module(module, index)
        except (KeyError, TypeError, ValueError) as exc:
            where = f"modules.{index}"
            converter.problems.append(FieldProblem(where, f"not a Timor module: {exc!r}"))
        if len(converter.problems) > before:
            if skip_unsupported:
                skipped.extend(converter.problems[before:])
                del converter.problems[before:]
            continue
        parts.extend(converted)
        parts_of[str(module["header"]["ID"])] = tuple(p["id"] for p in converted)
    if converter.problems:
        raise TimorUnsupported(converter.problems)
    if not parts:
        raise TimorUnsupported([FieldProblem("modules", "no module armsynth can express")])
    catalog_name = name or re.sub(r"[^A-Za-z0-9_.-]", "-", source.parent.name or "timor")
    out.mkdir(parents=True, exist_ok=True)
    header: dict[str, Any] = {
        "name": catalog_name,
        "description": f"Timor module database {source.parent.name!r}, converted",
        "currency": "EUR",
    }
    if isinstance(data, dict) and data.get("ignore_collisions") == "rigid_via_joint":
        header["self_contact_joints"] = 2  # bodies one joint apart do not count
    (out / "catalog.json").write_text(json.dumps(header, indent=1), encoding="utf-8")
    (out / "parts.json").write_text(json.dumps({"parts": parts}, indent=1), encoding="utf-8")
    for file, data in converter.files.items():
        (out / file).parent.mkdir(parents=True, exist_ok=True)
        (out / file).write_bytes(data)
    return ConvertedCatalog(out, parts_of, tuple(skipped))
