"""Writes the shipped catalogs' part files from the figures they derive from.

Run ``python -m parts_catalog.generate`` after changing a figure here; a test checks
that the committed JSON equals what this writes. Users who want other prices edit a
copy of a catalog directory and point armsynth at it (``--catalog DIR``).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from parts_catalog import CATALOGS_DIR

Json = dict[str, Any]

# --- HEBI X-series (see hebi-x/README.md for sources and the choices made) -------------

X_TYPE = "hebi-x"
ACTUATOR_POLARITY = "A"
PASSIVE_POLARITY = "B"

# model: (mass kg, peak N·m, continuous N·m, max speed RPM, placeholder price). Peak
# torque, speed and mass as HEBI's SDK (hebi-py 2.16) has them; continuous from the name.
X_ACTUATORS: dict[str, tuple[float, float, float, float, float]] = {
    "X5-1": (0.315, 2.5, 1.0, 90.0, 3300.0),
    "X5-4": (0.335, 7.0, 4.0, 32.0, 3700.0),
    "X5-9": (0.360, 13.0, 9.0, 14.0, 4100.0),
    "X8-3": (0.460, 8.0, 3.0, 110.0, 4300.0),
    "X8-9": (0.480, 23.0, 9.0, 39.0, 4700.0),
    "X8-16": (0.500, 44.0, 16.0, 20.0, 5100.0),
}
# gearbox reductions, as HEBI publishes them (docs.hebi.us, the X-series spec sheets)
X_GEAR_RATIO = {
    "X5-1": 272.22,
    "X5-4": 762.22,
    "X5-9": 1742.22,
    "X8-3": 272.22,
    "X8-9": 762.22,
    "X8-16": 1462.22,
}
# rotor inertia at the motor (kg·m²): NOT published by HEBI. An estimate of the order of
# magnitude, from the motor each series must have: at the motor an X5 gives about
# 2.5 N·m / 272 ≈ 9 mN·m at about 2,560 rad/s no-load, an X8 about 8 N·m / 272 ≈ 29 mN·m at
# 3,100 rad/s, the class of 16-20 mm and 22-25 mm brushless motors, whose rotors are
# about 0.2 and 0.8 g·cm². The armature (rotor · ratio²) is this times the ratio squared.
X_ROTOR_INERTIA_KGM2 = {"X5": 2e-8, "X8": 8e-8}
X_OUTPUT_OFFSET_M = {"X5": 0.03105, "X8": 0.0451}
X_COM_M = {"X5": (-0.0142, -0.0031, 0.0165), "X8": (-0.0145, -0.0031, 0.0242)}
X_INERTIA = {
    "X5": {
        "ixx": 1.5e-4,
        "iyy": 2.55e-4,
        "izz": 3.50e-4,
        "ixy": 3.41e-5,
        "ixz": 1.18e-5,
        "iyz": 2.29e-6,
    },
    "X8": {
        "ixx": 2.46e-4,
        "iyy": 3.80e-4,
        "izz": 4.63e-4,
        "ixy": 4.44e-5,
        "ixz": 2.66e-5,
        "iyz": 4.22e-6,
    },
}
X_ENVELOPE_M = (0.1096, 0.073)  # length along x, width along y; height = output offset
X_BODY_BEHIND_AXIS_M = 0.0731

# bracket: (mass kg, com, output xyz, output roll rad, placeholder price), as HEBI's SDK
# has them (its robot model puts every heavy bracket's com 0.02 m to the side)
X_BRACKETS: dict[
    str, tuple[float, tuple[float, float, float], tuple[float, float, float], float, float]
] = {
    "X5LightLeft": (0.100, (0, 0.0215, 0.02), (0, 0.043, 0.04), -math.pi / 2, 110.0),
    "X5LightRight": (0.100, (0, -0.0215, 0.02), (0, -0.043, 0.04), math.pi / 2, 110.0),
    "X5HeavyLeftInside": (0.215, (0, -0.02, 0.0275), (0, -0.0225, 0.055), -math.pi / 2, 180.0),
    "X5HeavyLeftOutside": (0.215, (0, 0.02, 0.0275), (0, 0.0375, 0.055), -math.pi / 2, 180.0),
    "X5HeavyRightInside": (0.215, (0, 0.02, 0.0275), (0, 0.0225, 0.055), math.pi / 2, 180.0),
    "X5HeavyRightOutside": (0.215, (0, -0.02, 0.0275), (0, -0.0375, 0.055), math.pi / 2, 180.0),
}
LINK_EDGE_M = 0.02  # e, as in HEBI's SDK (hebi-py 2.16) and xacros
LINK_MASS_PER_M = 0.4  # kg/m; a link weighs 0.4·extension + 0.199 kg (hebi-py 2.16)
LINK_MASS_FIXED_KG = 0.199
LINK_TUBE_RADIUS_M = 0.016
LINK_EXTENSIONS_M = (0.15, 0.25, 0.325, 0.4, 0.5)
LINK_CUT_RANGE_M = (0.1, 0.6)  # the extensions a cut-to-length copy cuts between
LINK_PRICE_PER_M = 100.0  # a link costs 60 + 100 per metre of extension
LINK_TWISTS = (
    ("0", 0.0, "0"),
    ("90", math.pi / 2, "π/2"),
    ("180", math.pi, "π"),
    ("270", -math.pi / 2, "-π/2"),
)
PLATE_M = 0.006


def _pose(xyz: tuple[float, ...], rpy: tuple[float, ...] = (0.0, 0.0, 0.0)) -> Json:
    out: Json = {"xyz": [round(v, 12) for v in xyz]}
    if any(rpy):
        out["rpy"] = [round(v, 15) for v in rpy]
    return out


def _box(
    size: tuple[float, ...], xyz: tuple[float, ...], rpy: tuple[float, ...] = (0, 0, 0)
) -> Json:
    return {"box": {"size": [round(v, 12) for v in size]}, "pose": _pose(xyz, rpy)}


def _cylinder(
    radius: float, length: float, xyz: tuple[float, ...], rpy: tuple[float, ...] = (0, 0, 0)
) -> Json:
    return {"cylinder": {"radius": radius, "length": round(length, 12)}, "pose": _pose(xyz, rpy)}


def _sphere_inertia(mass: float, radius: float = 0.06) -> Json:
    i = 0.4 * mass * radius * radius
    return {"ixx": round(i, 12), "iyy": round(i, 12), "izz": round(i, 12)}


def hebi_actuators() -> list[Json]:
    parts = []
    for model, (mass, peak, cont, rpm, price) in X_ACTUATORS.items():
        size = model[:2]
        h = X_OUTPUT_OFFSET_M[size]
        length, width = X_ENVELOPE_M
        centre_x = length / 2 - X_BODY_BEHIND_AXIS_M
        parts.append(
            {
                "id": model,
                "name": f"HEBI {model} actuator",
                "kind": "actuator",
                "price": price,
                "mass_kg": mass,
                "com_m": list(X_COM_M[size]),
                "inertia_kgm2": X_INERTIA[size],
                "geometry": [_box((length, width, h), (centre_x, 0.0, h / 2))],
                "input": {"type": X_TYPE, "polarity": ACTUATOR_POLARITY},
                "output": {"type": X_TYPE, "polarity": ACTUATOR_POLARITY},
                "actuator": {
                    "joint_pose": _pose((0.0, 0.0, h)),
                    "peak_torque_nm": peak,
                    "continuous_torque_nm": cont,
                    "max_speed_rad_s": round(rpm * 2 * math.pi / 60, 12),
                    "gear_ratio": X_GEAR_RATIO[model],
                    "rotor_inertia_kgm2": X_ROTOR_INERTIA_KGM2[size],
                },
                "hrdf": {"element": "actuator", "type": model},
            }
        )
    return parts


def hebi_brackets() -> list[Json]:
    parts = []
    for model, (mass, com, out_xyz, roll, price) in X_BRACKETS.items():
        y_out, z_out = out_xyz[1], out_xyz[2]
        side = 1.0 if y_out > 0 else -1.0
        # a base plate on the input face and a side plate behind the output face
        base_plate = _box((0.05, abs(y_out) + 0.025, PLATE_M), (0.0, y_out / 2, PLATE_M / 2))
        side_plate = _box(
            (0.05, PLATE_M, z_out + 0.02), (0.0, y_out - side * PLATE_M / 2, (z_out + 0.02) / 2)
        )
        parts.append(
            {
                "id": model,
                "name": f"HEBI {model} bracket",
                "kind": "bracket",
                "price": price,
                "mass_kg": mass,
                "com_m": list(com),
                "inertia_kgm2": _sphere_inertia(mass),
                "geometry": [base_plate, side_plate],
                "input": {"type": X_TYPE, "polarity": PASSIVE_POLARITY},
                "output": {
                    "type": X_TYPE,
                    "polarity": PASSIVE_POLARITY,
                    "pose": _pose(out_xyz, (roll, 0.0, 0.0)),
                },
                "hrdf": {"element": "bracket", "type": model},
            }
        )
    return parts


def hebi_links(extensions_m: tuple[float, ...] = LINK_EXTENSIONS_M) -> list[Json]:
    """HEBI X-series links: each extension (m) at each of the four twists."""
    parts = []
    e = LINK_EDGE_M
    for ext in extensions_m:
        for tag, twist, shown in LINK_TWISTS:
            mass = LINK_MASS_PER_M * ext + LINK_MASS_FIXED_KG
            tube = ext - 0.0254
            parts.append(
                {
                    "id": f"link-{round(ext * 1000)}-{tag}",
                    "name": f"HEBI X-series link, extension {ext} m, twist {shown}",
                    "label": f"link({ext:g}, {shown})",
                    "kind": "link",
                    "price": round(60.0 + LINK_PRICE_PER_M * ext, 2),
                    "mass_kg": round(mass, 12),
                    "com_m": [ext / 2, 0.0, e],
                    "inertia_kgm2": {
                        "ixx": round(mass * LINK_TUBE_RADIUS_M**2, 12),
                        "iyy": round(mass * ext * ext / 12, 12),
                        "izz": round(mass * ext * ext / 12, 12),
                    },
                    "geometry": [
                        _cylinder(
                            LINK_TUBE_RADIUS_M, tube, (ext / 2, 0.0, e), (0.0, math.pi / 2, 0.0)
                        )
                    ],
                    "input": {"type": X_TYPE, "polarity": PASSIVE_POLARITY},
                    "output": {
                        "type": X_TYPE,
                        "polarity": PASSIVE_POLARITY,
                        "pose": _pose(
                            (ext, -e * math.sin(twist), e * (1 + math.cos(twist))),
                            (twist, 0.0, 0.0),
                        ),
                    },
                    "hrdf": {
                        "element": "link",
                        "type": "X5",
                        "extension_m": ext,
                        "twist_rad": twist,
                    },
                }
            )
    return parts


def hebi_cut_links(extension_range_m: tuple[float, float] = LINK_CUT_RANGE_M) -> list[Json]:
    """HEBI X-series links cut to length, one per twist: each entry is the link at the
    shortest extension of the range, as `hebi_links` makes it, and grows along x at
    HEBI's 0.4 kg and (in this catalog's prices) 100 per metre."""
    shortest, longest = extension_range_m
    parts = []
    for (tag, _, shown), link in zip(LINK_TWISTS, hebi_links((shortest,)), strict=True):
        link.update(
            id=f"link-cut-{tag}",
            name=f"HEBI X-series link cut to length ({shortest:g} to {longest:g} m), twist {shown}",
            label=f"link(cut, {shown})",
            cut_to_length={
                "extension_range_m": [shortest, longest],
                "price_per_m": LINK_PRICE_PER_M,
                "mass_per_m": LINK_MASS_PER_M,
            },
        )
        parts.append(link)
    return parts


def hebi_base() -> list[Json]:
    return [
        {
            "id": "base-plate",
            "name": "Base plate for X-series actuators",
            "kind": "base",
            "price": 150.0,
            "mass_kg": 0.3,
            "com_m": [0.0, 0.0, 0.006],
            "inertia_kgm2": {"ixx": 3.6e-4, "iyy": 3.6e-4, "izz": 7.2e-4},
            "geometry": [_box((0.12, 0.12, 0.012), (0.0, 0.0, 0.006))],
            "output": {"type": X_TYPE, "polarity": PASSIVE_POLARITY, "pose": _pose((0, 0, 0.012))},
        }
    ]


def _ee(
    pid: str,
    name: str,
    price: float,
    mass: float,
    com: tuple[float, float, float],
    inertia: Json,
    geometry: list[Json],
    tool: Json,
    hrdf_type: str | None = None,
) -> Json:
    part: Json = {
        "id": pid,
        "name": name,
        "kind": "end_effector",
        "price": price,
        "mass_kg": mass,
        "com_m": list(com),
        "inertia_kgm2": inertia,
        "geometry": geometry,
        "input": {"type": X_TYPE, "polarity": PASSIVE_POLARITY},
        "tool_pose": tool,
    }
    if hrdf_type is not None:
        part["hrdf"] = {"element": "end-effector", "type": hrdf_type}
    return part


# HEBI's X5 parallel gripper as its SDK models it (HRDF end effector "X5Parallel")
X5_PARALLEL_MASS_KG = 0.2464
X5_PARALLEL_COM_Z_M = 0.045
X5_PARALLEL_TOOL_Z_M = 0.095

TORCH_TILT_RAD = math.radians(22.5)
TORCH_NECK_M = 0.15
TORCH_TIP_M = 0.06


def hebi_end_effectors() -> list[Json]:
    tip_x = TORCH_TIP_M * math.sin(TORCH_TILT_RAD)
    tip_z = TORCH_NECK_M + TORCH_TIP_M * math.cos(TORCH_TILT_RAD)
    return [
        _ee(
            "gripper",
            "HEBI X5 parallel gripper",
            1500.0,
            X5_PARALLEL_MASS_KG,
            (0.0, 0.0, X5_PARALLEL_COM_Z_M),
            {"ixx": 2.6e-4, "iyy": 2.6e-4, "izz": 1.1e-4},
            [
                _cylinder(0.0225, 0.0075, (0, 0, 0.00375)),
                _box((0.1, 0.03, 0.04), (0.0, 0.0, 0.0275)),
                _box((0.012, 0.02, 0.05), (0.03, 0.0, 0.0725)),
                _box((0.012, 0.02, 0.05), (-0.03, 0.0, 0.0725)),
            ],
            _pose((0.0, 0.0, X5_PARALLEL_TOOL_Z_M)),
            "X5Parallel",
        ),
        _ee(
            "welding-torch",
            "Welding torch, 22.5° swan neck",
            2200.0,
            0.45,
            (0.0, 0.0, 0.07),
            {"ixx": 9e-4, "iyy": 9e-4, "izz": 1e-4},
            [
                _cylinder(0.025, 0.08, (0.0, 0.0, 0.04)),
                {"mesh": {"file": "meshes/welding-torch-neck.stl"}},
            ],
            _pose((tip_x, 0.0, tip_z), (0.0, TORCH_TILT_RAD, 0.0)),
        ),
        _ee(
            "sealing-gun",
            "Sealant gun, straight 0.15 m nozzle",
            1200.0,
            0.35,
            (0.0, 0.0, 0.05),
            {"ixx": 4e-4, "iyy": 4e-4, "izz": 6e-5},
            [_cylinder(0.025, 0.1, (0.0, 0.0, 0.05)), _cylinder(0.006, 0.045, (0.0, 0.0, 0.1225))],
            _pose((0.0, 0.0, 0.15)),
        ),
        _ee(
            "flange",
            "Plain tool flange (tool point on its face)",
            60.0,
            0.05,
            (0.0, 0.0, 0.005),
            {"ixx": 1.2e-5, "iyy": 1.2e-5, "izz": 2.3e-5},
            [_cylinder(0.03, 0.01, (0.0, 0.0, 0.005))],
            _pose((0.0, 0.0, 0.01)),
        ),
    ]


# --- tiny: a few parts, so that every design to a small depth can be enumerated -------


def tiny_parts() -> dict[str, list[Json]]:
    t = "tiny"
    joint = {"joint_pose": _pose((0, 0, 0.04)), "position_limits_rad": [-2.8, 2.8]}
    geometry_j = [_box((0.06, 0.06, 0.04), (0.0, 0.0, 0.02))]

    def actuator(
        pid: str, mass: float, peak: float, cont: float, speed: float, price: float
    ) -> Json:
        return {
            "id": pid,
            "name": f"tiny actuator {pid}",
            "kind": "actuator",
            "price": price,
            "mass_kg": mass,
            "com_m": [0, 0, 0.02],
            "inertia_kgm2": {"ixx": 1e-4, "iyy": 1e-4, "izz": 1e-4},
            "geometry": geometry_j,
            "input": {"type": t, "polarity": "A"},
            "output": {"type": t, "polarity": "A"},
            "actuator": {
                **joint,
                "peak_torque_nm": peak,
                "continuous_torque_nm": cont,
                "max_speed_rad_s": speed,
            },
        }

    def passive(
        pid: str,
        kind: str,
        price: float,
        out: Json,
        geometry: list[Json],
        mass: float,
        orientations: list[float] | None = None,
    ) -> Json:
        inp: Json = {"type": t, "polarity": "B"}
        if orientations:
            inp["mount_orientations_deg"] = orientations
        return {
            "id": pid,
            "name": f"tiny {kind} {pid}",
            "kind": kind,
            "price": price,
            "mass_kg": mass,
            "com_m": [0, 0, 0.01],
            "inertia_kgm2": {"ixx": 1e-4, "iyy": 1e-4, "izz": 1e-4},
            "geometry": geometry,
            "input": inp,
            "output": {"type": t, "polarity": "B", "pose": out},
        }

    return {
        "parts.json": [
            {
                "id": "tbase",
                "name": "tiny base",
                "kind": "base",
                "price": 1.0,
                "mass_kg": 1.0,
                "inertia_kgm2": {"ixx": 1e-3, "iyy": 1e-3, "izz": 1e-3},
                "geometry": [_box((0.1, 0.1, 0.01), (0, 0, 0.005))],
                "output": {"type": t, "polarity": "B", "pose": _pose((0, 0, 0.01))},
            },
            actuator("J1", 0.30, 4.0, 2.0, 3.0, 10.0),
            actuator("J1-strong", 0.35, 12.0, 8.0, 1.5, 14.0),
            passive(
                "elbow",
                "bracket",
                2.0,
                _pose((0, 0, 0.05), (math.pi / 2, 0, 0)),
                [_box((0.04, 0.04, 0.01), (0, 0, 0.005))],
                0.1,
                [0.0, 90.0],
            ),
            passive(
                "rod-200",
                "link",
                3.0,
                _pose((0.2, 0, 0)),
                [_cylinder(0.015, 0.14, (0.1, 0, 0.0), (0, math.pi / 2, 0))],
                0.2,
            ),
            passive(
                "rod-350",
                "link",
                4.0,
                _pose((0.35, 0, 0)),
                [_cylinder(0.015, 0.29, (0.175, 0, 0.0), (0, math.pi / 2, 0))],
                0.3,
            ),
            {
                "id": "tip",
                "name": "tiny tool tip",
                "kind": "end_effector",
                "price": 1.0,
                "mass_kg": 0.05,
                "inertia_kgm2": {"ixx": 1e-5, "iyy": 1e-5, "izz": 1e-5},
                "geometry": [_cylinder(0.01, 0.04, (0, 0, 0.02))],
                "input": {"type": t, "polarity": "B"},
                "tool_pose": _pose((0, 0, 0.05)),
            },
        ]
    }


def torch_neck_stl() -> bytes:
    """The swan neck of the welding torch: a tube from the body to the contact tip."""
    from core.model.stl import tube_triangles, write_stl

    bend = [
        (
            TORCH_TIP_M * math.sin(TORCH_TILT_RAD) * k / 4,
            0.0,
            TORCH_NECK_M + TORCH_TIP_M * math.cos(TORCH_TILT_RAD) * k / 4 - 0.005,
        )
        for k in range(5)
    ]
    points = [(0.0, 0.0, 0.08), (0.0, 0.0, TORCH_NECK_M - 0.005), *bend[1:]]
    return write_stl(tube_triangles(np.array(points), 0.009, sides=12))


HEBI_CUT_HEADER = {
    "name": "hebi-x-cut",
    "description": "The hebi-x catalog with its links cut to any length from "
    f"{LINK_CUT_RANGE_M[0]:g} to {LINK_CUT_RANGE_M[1]:g} m (to the millimetre) instead "
    "of five lengths.",
    "currency": "USD",
    "extends": "hebi-x",
}


def render() -> dict[Path, str]:
    """Every generated file and its text."""
    files = {
        CATALOGS_DIR / "hebi-x" / "actuators.json": {"parts": hebi_actuators()},
        CATALOGS_DIR / "hebi-x" / "brackets.json": {"parts": hebi_brackets()},
        CATALOGS_DIR / "hebi-x" / "links.json": {"parts": hebi_links()},
        CATALOGS_DIR / "hebi-x" / "bases.json": {"parts": hebi_base()},
        CATALOGS_DIR / "hebi-x" / "end_effectors.json": {"parts": hebi_end_effectors()},
        **{CATALOGS_DIR / "tiny" / k: {"parts": v} for k, v in tiny_parts().items()},
        CATALOGS_DIR / "hebi-x-cut" / "catalog.json": HEBI_CUT_HEADER,
        CATALOGS_DIR / "hebi-x-cut" / "links.json": {"parts": hebi_cut_links()},
    }
    return {p: json.dumps(v, indent=1, ensure_ascii=False) + "\n" for p, v in files.items()}


def write_hebi_with_extensions(directory: Path, extensions_m: tuple[float, ...]) -> Path:
    """A copy of the ``hebi-x`` catalog in ``directory`` whose links come in
    ``extensions_m`` (m) instead of the shipped five: what a user who cuts tubes to
    many lengths would list. The kits stay valid when it includes the shipped five."""
    shutil.copytree(CATALOGS_DIR / "hebi-x", directory, dirs_exist_ok=True)
    links = json.dumps({"parts": hebi_links(extensions_m)}, indent=1, ensure_ascii=False)
    (directory / "links.json").write_text(links + "\n", encoding="utf-8")
    header = json.loads((CATALOGS_DIR / "hebi-x" / "catalog.json").read_text(encoding="utf-8"))
    header["name"] = f"hebi-x-{len(extensions_m)}-extensions"
    header["description"] += f" Links in {len(extensions_m)} extensions."
    (directory / "catalog.json").write_text(json.dumps(header), encoding="utf-8")
    return directory


def main() -> None:
    mesh = CATALOGS_DIR / "hebi-x" / "meshes" / "welding-torch-neck.stl"
    mesh.parent.mkdir(parents=True, exist_ok=True)
    mesh.write_bytes(torch_neck_stl())
    for path, text in render().items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
