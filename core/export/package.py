"""The package handed to the user: a ROS 2 package directory (or zip) for a found design.

Contents: ``package.xml`` and ``CMakeLists.txt`` (ament_cmake), ``urdf/<name>.urdf``,
``meshes/`` (when a part has a mesh), ``launch/display.launch.py`` and
``rviz/display.rviz``, ``mjcf/<name>.xml`` (MuJoCo), ``hrdf/<name>.hrdf`` (HEBI's SDK,
when every part is a HEBI part), ``design.json`` (parts in order, connections, bill of
materials, cost), ``trajectory.csv`` (``trajectory, frame, t, joint_1..joint_n``: the
joint values that put ``tcp`` on the task's frames), ``report.json`` (the evaluation
and the search's figures) and a ``README.md`` listing exactly these files.
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
import zipfile
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from core.evaluation.result import Evaluation
from core.export.hebi_arm import RUN_ARM, arm_config, gains_xml, write_waypoints
from core.export.hrdf import design_to_hrdf, hrdf_problem
from core.export.motion_files import write_motion_csv, write_plots
from core.export.moveit import RosJoint, disabled_pairs, moveit_files
from core.export.package_readme import readme
from core.export.ros import (
    INSTALLED_FOLDERS,
    cmake_lists,
    launch_file,
    package_xml,
    ros_package_name,
    rviz_config,
)
from core.export.ros_test import PACKAGE_TEST
from core.export.urdf import CONTINUOUS_URDF_LIMIT_RAD as CONTINUOUS
from core.export.urdf import mesh_file_names, write_urdf
from core.export.xacro import macro_xacro, robot_xacro
from core.kinematics.arm import build_arm
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.objective import design_cost
from core.model.placement import BasePlacement, PlacedBase, placed_task
from core.model.serial import to_json
from core.model.task import Task
from core.motion.mjcf import Drive, MjcfOptions, design_to_mjcf, scene_mjcf
from core.motion.simulate import feedback_gains
from core.motion.timing import TimingOptions


def bill_of_materials(design: Design, catalog: Catalog) -> list[dict[str, Any]]:
    """Parts with counts and prices, in the order they first appear; a link cut to
    length also gives the extension to cut it to (``cut_to_m``, m)."""
    counts = Counter(c.part_id for c in design.chain)
    rows = []
    for pid in dict.fromkeys(c.part_id for c in design.chain):
        part = catalog.part(pid)
        row: dict[str, Any] = {
            "part": pid,
            "name": part.name,
            "kind": str(part.kind),
            "count": counts[pid],
            "unit_price": part.price,
            "price": round(part.price * counts[pid], 2),
        }
        if part.cut_to_m is not None:
            row["cut_to_m"] = part.cut_to_m
        rows.append(row)
    return rows


def design_document(
    design: Design, catalog: Catalog, task: Task, placement: BasePlacement | None = None
) -> dict[str, Any]:
    """The ``design.json`` of a package. ``placement``: where the search stood the base
    of a task with a base region; ``base`` is then that pose, and ``base_placement``
    says how far it is from the task's base pose, in which region."""
    bom = bill_of_materials(design, catalog)
    placed = task if placement is None else placed_task(task, placement)
    parts = []
    for index, (part, conn) in enumerate(zip(design.parts(catalog), design.chain, strict=True)):
        entry: dict[str, Any] = {
            "index": index,
            "part": part.id,
            "label": part.label,
            "kind": str(part.kind),
        }
        if index > 0:
            entry["mounted_on"] = design.chain[index - 1].part_id
            entry["orientation_deg"] = conn.orientation_deg
        if part.cut_to_m is not None:
            entry["cut_to_m"] = part.cut_to_m
        parts.append(entry)
    objective = task.objective
    return {
        "name": task.name,
        "catalog": catalog.name,
        "catalog_version": catalog.version,
        "one_line": design.one_line(catalog),
        "dof": design.dof(catalog),
        "parts": parts,
        "design": design.to_json(),
        "base": placed.base.model_dump(exclude_none=True),
        **_base_placement(task, placement),
        "bill_of_materials": bom,
        "total_price": round(sum(r["price"] for r in bom), 2),
        "currency": catalog.currency,
        "objective": objective,
        "cost": design_cost(design.parts(catalog), objective),
    }


def _base_placement(task: Task, placement: BasePlacement | None) -> dict[str, Any]:
    if placement is None or task.base.region is None:
        return {}
    return {
        "base_placement": {
            "offset_m": list(placement.offset_m),
            "yaw_rad": placement.yaw_rad,
            "region": task.base.region.model_dump(exclude_none=True),
            "task_base": task.base.model_dump(exclude_none=True, exclude={"region"}),
            "message": PlacedBase.of(task, placement).message,
        }
    }


def turn_shifts(evaluation: Evaluation) -> list[np.ndarray]:
    """Per trajectory, the whole turns (rad) subtracted from its joints so that they start
    within (-π, π] (the URDF's limits are ±2π). A cycle moves continuously from one
    trajectory to the next: all of its trajectories take the shift of where it starts."""
    shifts = []
    if evaluation.cycle is not None:
        shift = np.round(_start_q_rad(evaluation) / (2 * math.pi)) * 2 * math.pi
        return [shift for _ in evaluation.trajectories]
    for trajectory in evaluation.trajectories:
        qs = np.array([f.q_rad for f in trajectory.frames])
        first = qs[0] if qs.size else np.zeros(0)
        shifts.append(np.round(first / (2 * math.pi)) * 2 * math.pi)
    return shifts


def home_q_rad(evaluation: Evaluation) -> np.ndarray:
    """The package's home pose, where the motion starts: the task's home, else the first
    trajectory's first frame (as ``trajectory.csv`` gives it, whole turns taken off)."""
    home: np.ndarray = _start_q_rad(evaluation) - turn_shifts(evaluation)[0]
    return home


def _start_q_rad(evaluation: Evaluation) -> np.ndarray:
    """Where the motion starts (rad, no turns taken off): the cycle's home, else the first
    frame of the trajectory it does first."""
    cycle = evaluation.cycle
    if cycle is not None and cycle.home_rad is not None:
        return np.array(cycle.home_rad)
    first = evaluation.trajectories[0]
    if cycle is not None:
        first = next(t for t in evaluation.trajectories if t.name == cycle.order[0])
    return np.asarray(first.frames[0].q_rad, dtype=float)


def home_gains(
    design: Design, catalog: Catalog, prepared: PreparedTask, q_rad: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The simulated run's position gains (`feedback_gains`) at the pose ``q_rad``."""
    chain = list(zip(design.parts(catalog), design.chain, strict=True))
    arm = build_arm(chain, prepared.context, with_geometry=False)  # (the masses only)
    data = arm.model.createData()
    mass_matrix = pin.crba(arm.model, data, q_rad)
    mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
    return feedback_gains(mass_matrix)


def joint_table(evaluation: Evaluation) -> list[list[Any]]:
    """Rows of ``trajectory.csv``, joints shifted by `turn_shifts`; ``t`` is the user's
    time, else the frame's time in the timed motion, else empty."""
    rows: list[list[Any]] = []
    motion = evaluation.motion
    for index, (trajectory, shift) in enumerate(
        zip(evaluation.trajectories, turn_shifts(evaluation), strict=True)
    ):
        qs = np.array([f.q_rad for f in trajectory.frames])
        if qs.size:
            qs = qs - shift
        for k, frame in enumerate(qs):
            if trajectory.times_s is not None:
                t: Any = trajectory.times_s[k]
            elif motion is not None:
                t = f"{float(motion.trajectories[index].frame_times_s[k]):.6f}"
            else:
                t = ""
            rows.append([trajectory.name, k, t, *[f"{v:.9f}" for v in frame]])
    return rows


def write_package(
    directory: str | Path,
    design: Design,
    catalog: Catalog,
    task: Task,
    evaluation: Evaluation,
    search_summary: dict[str, Any] | None = None,
    placement: BasePlacement | None = None,
) -> Path:
    """Write the package into ``directory`` (created, or an existing empty directory).

    The ROS package is named after the task (`package_name`), whatever the directory's
    name; mesh URIs are ``package://<that name>/meshes/...``. ``placement``: where the
    search stood the base of a task with a base region (`SearchResult.placement`);
    every file places the arm there.
    """
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    doc = design_document(design, catalog, task, placement)
    if placement is not None:
        task = placed_task(task, placement)
    name = package_name(task)
    base = task.base.to_pose().matrix()
    payload = (task.payload.mass, task.payload.com) if task.payload.mass > 0 else None
    urdf_path = write_urdf(design, catalog, root, name, base, payload, package=name)
    (root / "design.json").write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    report = {"evaluation": to_json(evaluation), "search": search_summary or {}}
    (root / "report.json").write_text(json.dumps(report, indent=1, ensure_ascii=False) + "\n")
    nq = design.dof(catalog)
    with open(root / "trajectory.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(["trajectory", "frame", "t", *[f"joint_{k + 1}" for k in range(nq)]])
        writer.writerows(joint_table(evaluation))
    actuators = [p.actuator for p in design.parts(catalog) if p.actuator is not None]
    prepared = prepare(task, catalog)
    if evaluation.motion is not None and evaluation.motion.sampled:
        write_motion_csv(root / "motion.csv", evaluation.motion, turn_shifts(evaluation), actuators)
        write_plots(root / "plots", evaluation.motion, actuators, task.tolerance.position)
    home = home_q_rad(evaluation)
    kp, kd = home_gains(design, catalog, prepared, home)
    meshes = mesh_file_names(design.parts(catalog))
    drive = Drive(tuple(kp), tuple(kd), tuple(float(v) for v in home))
    mesh_files = tuple((path, f"../meshes/{file}") for path, file in meshes.items())
    mjcf = design_to_mjcf(design, catalog, prepared, name, MjcfOptions(drive, mesh_files))
    (root / "mjcf").mkdir(exist_ok=True)
    (root / "mjcf" / f"{name}.xml").write_text(mjcf, encoding="utf-8")
    scene = scene_mjcf(prepared, name, f"{name}.xml")
    (root / "mjcf" / "scene.xml").write_text(scene, encoding="utf-8")
    no_hrdf = hrdf_problem(design, catalog)
    if no_hrdf is None:
        (root / "hrdf").mkdir(exist_ok=True)
        hrdf = design_to_hrdf(design, catalog, base, payload)
        (root / "hrdf" / f"{name}.hrdf").write_text(hrdf, encoding="ascii")
        if evaluation.motion is not None and evaluation.motion.sampled:
            (root / "hebi").mkdir(exist_ok=True)
            (root / "hebi" / "arm.cfg.yaml").write_text(arm_config(name, nq))
            (root / "hebi" / "gains.xml").write_text(gains_xml(kp, kd, actuators))
            write_waypoints(root / "hebi" / "waypoints.csv", evaluation, turn_shifts(evaluation))
            (root / "hebi" / "run_arm.py").write_text(RUN_ARM)
    _write_ros2(root, name, urdf_path, design, catalog, prepared, home)
    (root / "launch").mkdir(exist_ok=True)
    (root / "launch" / "display.launch.py").write_text(launch_file(name, urdf_path.name))
    (root / "rviz").mkdir(exist_ok=True)
    (root / "rviz" / "display.rviz").write_text(rviz_config())
    folders = tuple(d for d in INSTALLED_FOLDERS if (root / d).is_dir())
    (root / "CMakeLists.txt").write_text(cmake_lists(name, folders))
    description = f"Arm designed by armsynth for task {task.name}: {doc['one_line']}"
    (root / "package.xml").write_text(package_xml(name, description))
    why_no_hrdf = None if no_hrdf is None else str(no_hrdf)
    files = sorted([*_files(root), "README.md"])
    notes = tuple(n["message"] for n in (search_summary or {}).get("notes", ()))
    (root / "README.md").write_text(readme(name, doc, evaluation, files, why_no_hrdf, notes))
    return root


def _write_ros2(
    root: Path,
    name: str,
    urdf_path: Path,
    design: Design,
    catalog: Catalog,
    prepared: PreparedTask,
    home_rad: np.ndarray,
) -> None:
    """The xacro macro and top-level xacro of the URDF, the package's test, and the
    ros2_control and MoveIt configuration (`core.export.moveit`)."""
    urdf_xml = urdf_path.read_text(encoding="utf-8")
    files = {
        f"urdf/{name}_macro.xacro": macro_xacro(urdf_xml, name),
        f"urdf/{name}.urdf.xacro": robot_xacro(urdf_xml, name, (f"{name}_macro.xacro",)),
        "test/test_package.py": PACKAGE_TEST,
    }
    parts = design.parts(catalog)
    actuators = [p.actuator for p in parts if p.actuator is not None]
    joints = [
        RosJoint(
            name=f"joint_{k + 1}",
            lower_rad=a.position_limits_rad[0] if a.position_limits_rad else -CONTINUOUS,
            upper_rad=a.position_limits_rad[1] if a.position_limits_rad else CONTINUOUS,
            max_speed_rad_s=a.max_speed_rad_s,
            home_rad=float(home_rad[k]),
        )
        for k, a in enumerate(actuators)
    ]
    arm = build_arm(list(zip(parts, design.chain, strict=True)), prepared.context)
    acceleration = TimingOptions().max_joint_acceleration_rad_s2
    files |= moveit_files(urdf_xml, name, joints, disabled_pairs(parts, arm), acceleration)
    for path, text in files.items():
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text(text, encoding="utf-8")


def _files(root: Path) -> list[str]:
    return [p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()]


def zip_package(directory: str | Path, zip_path: str | Path) -> Path:
    """Zip a package directory (its folder at the zip's top), atomically."""
    root = Path(directory)
    target = Path(zip_path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, suffix=".zip.part")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    zf.write(path, Path(root.name) / path.relative_to(root))
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise
    return target


def package_name(task: Task) -> str:
    """The ROS package name for a task's arm (REP-144: ``weld-seam`` → ``weld_seam_arm``)."""
    return ros_package_name(f"{task.name} arm")
