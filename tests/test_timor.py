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
from core.kinematics.arm import ArmContext, build_arm, colliding_pairs, tcp_pose
from core.model.catalog import load_catalog
from core.model.design import Design
from tests.helpers import armsynth
from tests.oracles.timor_runner import run_timor

pytestmark = pytest.mark.slow  # timor-python runs in a process of its own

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


def test_a_goal_whose_orientation_is_free_is_solved_for_its_position(
    module_dbs: dict[str, str], tmp_path: Path
) -> None:
    """A 4-joint IMPROV arm cannot match a pose's orientation as well as its position:
    with the orientation tolerance at π (any orientation, as a Timor goal without
    Theta_R is) its evaluation reaches both goals, positions within 1 cm."""
    from core.evaluation.solve import evaluate
    from core.kinematics.prepared import prepare
    from core.model.task import parse_task

    converted = _convert(module_dbs, "IMPROV", tmp_path)
    catalog = load_catalog(converted.directory)
    design = Design.of(converted.chain(["1", "23", "5", "29", "7", "12"]))
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    goals = []
    for k, q in enumerate(([0.5, 0.5, -0.6, 0.7], [1.2, 0.3, -0.5, 0.4])):
        pose = tcp_pose(arm, np.array(q))
        xyz = [float(v) for v in pose[:3, 3]]
        goals.append({"name": f"goal_{k + 1}", "frames": [{"xyz": xyz, "rpy": [0.4, -1.1, 2.0]}]})
    task = {
        "end_effector": "12",
        "trajectories": goals,
        "tolerance": {"position": 0.01, "orientation": 3.1416},
        "order": "any",
    }
    evaluation = evaluate(design, prepare(parse_task(task), catalog))
    assert (evaluation.ok, evaluation.frames_reached) == (True, 2)


def test_self_contacts_are_timors_to_ten_micrometres(
    module_dbs: dict[str, str], tmp_path: Path
) -> None:
    """At 40 random configurations of each IMPROV assembly (its bodies one joint apart
    never count, as its database says): armsynth finds a self-contact exactly where
    Timor does, but where the nearest bodies touch to within 10 µm; both find some."""
    converted = _convert(module_dbs, "IMPROV", tmp_path)
    catalog = load_catalog(converted.directory)
    rng = np.random.default_rng(5)
    asked, ours = [], []
    for modules in ASSEMBLIES["IMPROV"]:
        design = Design.of(converted.chain(modules))
        context = ArmContext(self_contact_joints=catalog.self_contact_joints)
        arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), context)
        qs = rng.uniform(-2.5, 2.5, (40, arm.nq))
        asked.append({"modules": modules, "q": qs.tolist()})
        for q in qs:
            pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data, q)
            nearest = min(
                pin.computeDistance(arm.geometry, arm.geometry_data, k).min_distance
                for k in arm.self_pairs
            )
            hit = any(k in arm.self_pairs for k in colliding_pairs(arm, q))
            ours.append((hit, nearest))
    theirs = run_timor(
        {"do": "assemblies", "modules_json": module_dbs["IMPROV"], "assemblies": asked}
    )
    said = [s["self_collision"] for t in theirs for s in t["samples"]]
    differ = [abs(d) for (hit, d), timor in zip(ours, said, strict=True) if hit != timor]
    assert (catalog.self_contact_joints, all(d < 1e-5 for d in differ)) == (2, True)
    assert sum(said) > 5 and sum(hit for hit, _ in ours) > 5


def test_a_body_of_massless_parts_compiles_in_mujoco_with_its_masses_kept(
    module_dbs: dict[str, str], tmp_path: Path
) -> None:
    """Two IMPROV joint modules in a row: the body between them is two massless Timor
    bodies; then IMPROV's L5, whose moments break the triangle inequality. The MuJoCo
    model compiles (a massless moving body given MuJoCo's least mass, L5's moments
    balanced), and every other body keeps Pinocchio's mass."""
    import mujoco

    from core.kinematics.prepared import prepare
    from core.model.task import parse_task
    from core.motion.mjcf import design_to_mjcf

    converted = _convert(module_dbs, "IMPROV", tmp_path)
    catalog = load_catalog(converted.directory)
    design = Design.of(converted.chain(["1", "21", "21", "7", "21", "16"]))
    task = {"end_effector": "16", "trajectories": [{"frames": [{"xyz": [0.3, 0.0, 0.3]}]}]}
    prepared = prepare(parse_task(task), catalog)
    model = mujoco.MjModel.from_xml_string(design_to_mjcf(design, catalog, prepared, "arm"))
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    ours = [float(arm.model.inertias[j].mass) for j in range(1, arm.model.njoints)]
    theirs = [float(model.body(f"link_{j}").mass[0]) for j in range(1, arm.model.njoints)]
    assert min(ours) == 0.0
    assert theirs == pytest.approx([max(m, 1e-6) for m in ours], rel=1e-9)
