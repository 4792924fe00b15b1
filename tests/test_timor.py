"""Timor's module databases as catalogs, checked against timor-python itself (in its
own environment): forward kinematics, masses and gravity torques of assemblies of the
module sets that ship in its wheel equal armsynth's of the converted catalog."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from core.interop.timor_modules import (
    ConvertedCatalog,
    TimorUnsupported,
    convert_modules,
    read_vrml_triangles,
)
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.model.catalog import load_catalog
from core.model.design import Design
from tests.helpers import armsynth
from tests.oracles.timor_runner import run_timor

# serial assemblies, base first: IMPROV's with 4 joints, the primitives' with 3 (a
# planar set: its joints are parallel to the base's z, so its base is laid on its side)
ASSEMBLIES = {
    "IMPROV": [["1", "21", "14", "22", "16"], ["1", "23", "5", "29", "7", "12"]],
    "geometric_primitive_modules": [["base", "J2", "l_30", "J2", "l_45", "J2", "i_30", "eef"]],
}
TOLERANCE = 1e-6
SIDEWAYS = np.array(  # a base placed 0.2 m up, turned π/2 about x
    [[1.0, 0.0, 0.0, 0.1], [0.0, 0.0, -1.0, -0.05], [0.0, 1.0, 0.0, 0.2], [0.0, 0.0, 0.0, 1.0]]
)


@pytest.fixture(scope="module")
def module_dbs() -> dict[str, str]:
    found: dict[str, str] = run_timor({"do": "module_dbs"})
    return found


def _convert(module_dbs: dict[str, str], name: str, out: Path) -> ConvertedCatalog:
    return convert_modules(module_dbs[name], out / name, skip_unsupported=True)


def _compare(module_dbs: dict[str, str], name: str, tmp_path: Path) -> list[dict[str, Any]]:
    """armsynth's and Timor's figures for the assemblies of ``name`` at random q."""
    converted = _convert(module_dbs, name, tmp_path)
    catalog = load_catalog(converted.directory)
    rng = np.random.default_rng(7)
    ours, asked = [], []
    for modules in ASSEMBLIES[name]:
        design = Design.of(converted.chain(modules))
        chain = list(zip(design.parts(catalog), design.chain, strict=True))
        arm = build_arm(chain, ArmContext(base_in_world=SIDEWAYS))
        qs = rng.uniform(-2.0, 2.0, (4, arm.nq))
        ours.append((arm, qs, sum(p.inertial.mass_kg for p in design.parts(catalog))))
        asked.append({"modules": modules, "q": qs.tolist(), "base": SIDEWAYS.tolist()})
    theirs = run_timor({"do": "assemblies", "modules_json": module_dbs[name], "assemblies": asked})
    out = []
    for (arm, qs, mass), timor in zip(ours, theirs, strict=True):
        for q, sample in zip(qs, timor["samples"], strict=True):
            gravity = pin.computeGeneralizedGravity(arm.model, arm.data, q)
            out.append(
                {
                    "dof": (arm.nq, timor["dof"]),
                    "mass": abs(mass - timor["mass_kg"]),
                    "tcp": float(np.abs(tcp_pose(arm, q) - np.array(sample["tcp"])).max()),
                    "gravity": float(np.abs(gravity - np.array(sample["gravity_nm"])).max()),
                    "load": float(np.abs(gravity).max()),
                }
            )
    return out


@pytest.mark.parametrize("name", sorted(ASSEMBLIES))
def test_converted_assemblies_move_and_weigh_as_timors(
    module_dbs: dict[str, str], name: str, tmp_path: Path
) -> None:
    """At 4 random configurations of each assembly: the same joint count, mass, tcp pose
    and gravity torques as Timor's to 1e-6 (and the torques are loads, not zeros)."""
    rows = _compare(module_dbs, name, tmp_path)
    assert all(r["dof"][0] == r["dof"][1] for r in rows)
    assert max(max(r["mass"], r["tcp"], r["gravity"]) for r in rows) < TOLERANCE
    assert min(r["load"] for r in rows) > 0.05


def test_improv_converts_whole_each_joint_body_a_part(
    module_dbs: dict[str, str], tmp_path: Path
) -> None:
    """IMPROV's 16 modules become 24 parts: each 2-joint module three (actuator,
    actuator, link), joined by interfaces of their own."""
    converted = _convert(module_dbs, "IMPROV", tmp_path)
    catalog = load_catalog(converted.directory)
    kinds = [str(catalog.part(p).kind) for p in converted.parts_of["21"]]
    assert (len(converted.parts_of), len(catalog.parts), converted.skipped) == (16, 24, ())
    assert kinds == ["actuator", "actuator", "link"]


def test_a_prismatic_joint_is_refused_by_module_and_field(
    module_dbs: dict[str, str], tmp_path: Path
) -> None:
    """The primitives' prismatic module J1: refused naming it, and nothing is written."""
    out = tmp_path / "primitives"
    with pytest.raises(TimorUnsupported) as refused:
        convert_modules(module_dbs["geometric_primitive_modules"], out)
    assert [str(p) for p in refused.value.problems] == [
        "modules.0(J1).joints.0.type: a prismatic joint: armsynth's actuators are revolute"
    ]
    assert not out.exists()


def test_the_command_converts_and_lists_what_it_left_out(
    module_dbs: dict[str, str], tmp_path: Path
) -> None:
    """`armsynth catalog import-timor --skip-unsupported`: exit 0, the modules and parts
    counted, the prismatic module named as left out; the catalog loads."""
    out = tmp_path / "primitives"
    done = armsynth(
        "catalog", "import-timor", module_dbs["geometric_primitive_modules"], str(out),
        "--skip-unsupported",
    )  # fmt: skip
    lines = done.stdout.splitlines()
    assert (done.returncode, lines[0].split("  ", 1)[1].rsplit(" (", 1)[0]) == (
        0,
        "geometric_primitive_modules: 9 modules, 10 parts",
    )
    assert lines[1:] == [
        "  skipped modules.0(J1).joints.0.type: a prismatic joint: armsynth's actuators are "
        "revolute"
    ]
    assert len(load_catalog(out).parts) == 10


def test_a_vrml_face_set_is_read_as_triangles() -> None:
    """A quad and a triangle of an indexed face set: three triangles, fanned."""
    text = """#VRML V2.0 utf8
    Shape { geometry IndexedFaceSet { coord Coordinate { point [
      0 0 0, 1 0 0, 1 1 0, 0 1 0, 0 0 1 ] }
      coordIndex [ 0, 1, 2, 3, -1, 0, 1, 4, -1 ] } }"""
    triangles = read_vrml_triangles(text)
    assert triangles.tolist() == [
        [[0, 0, 0], [1, 0, 0], [1, 1, 0]],
        [[0, 0, 0], [1, 1, 0], [0, 1, 0]],
        [[0, 0, 0], [1, 0, 0], [0, 0, 1]],
    ]
