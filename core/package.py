"""The package handed to the user: a ROS package directory (or zip) for a found design.

Contents: ``package.xml``, ``urdf/<name>.urdf``, ``meshes/``, ``design.json`` (parts in
order, connections, bill of materials, cost), ``trajectory.csv`` (``trajectory, frame,
t, joint_1..joint_n``: the joint values that do the task), ``report.json`` (the
evaluation and the search's figures) and a short ``README.md``.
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

from core.catalog import Catalog
from core.design import Design
from core.evaluation import Evaluation
from core.search.costs import part_cost
from core.task import Task
from core.urdf import safe_name, write_urdf

PACKAGE_XML = """<?xml version="1.0"?>
<package format="3">
  <name>{name}</name>
  <version>0.1.0</version>
  <description>{description}</description>
  <maintainer email="armsynth@example.com">armsynth</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>urdf</exec_depend>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
"""


def bill_of_materials(design: Design, catalog: Catalog) -> list[dict[str, Any]]:
    """Parts with counts and prices, in the order they first appear."""
    counts = Counter(c.part_id for c in design.chain)
    rows = []
    for pid in dict.fromkeys(c.part_id for c in design.chain):
        part = catalog.part(pid)
        rows.append(
            {
                "part": pid,
                "name": part.name,
                "kind": str(part.kind),
                "count": counts[pid],
                "unit_price": part.price,
                "price": round(part.price * counts[pid], 2),
            }
        )
    return rows


def design_document(design: Design, catalog: Catalog, task: Task) -> dict[str, Any]:
    """The ``design.json`` of a package."""
    bom = bill_of_materials(design, catalog)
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
        parts.append(entry)
    objective = task.objective
    return {
        "name": task.name,
        "catalog": catalog.name,
        "one_line": design.one_line(catalog),
        "dof": design.dof(catalog),
        "parts": parts,
        "design": design.to_json(),
        "base": task.base.model_dump(exclude_none=True),
        "bill_of_materials": bom,
        "total_price": round(sum(r["price"] for r in bom), 2),
        "currency": catalog.currency,
        "objective": objective,
        "cost": sum(part_cost(catalog.part(c.part_id), objective) for c in design.chain),
    }


def joint_table(evaluation: Evaluation) -> list[list[Any]]:
    """Rows of ``trajectory.csv``; each trajectory's joints are shifted by whole turns so
    that they start within (-π, π] (the URDF's limits are ±2π)."""
    rows: list[list[Any]] = []
    for trajectory in evaluation.trajectories:
        qs = np.array([f.q_rad for f in trajectory.frames])
        if qs.size:
            turns = np.round(qs[0] / (2 * math.pi))
            qs = qs - turns * 2 * math.pi
        for k, frame in enumerate(qs):
            t = trajectory.times_s[k] if trajectory.times_s is not None else ""
            rows.append([trajectory.name, k, t, *[f"{v:.9f}" for v in frame]])
    return rows


def write_package(
    directory: str | Path,
    design: Design,
    catalog: Catalog,
    task: Task,
    evaluation: Evaluation,
    search_summary: dict[str, Any] | None = None,
) -> Path:
    """Write the package into ``directory`` (created; its name is the package name)."""
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    name = root.name
    base = task.base.to_pose().matrix()
    payload = (task.payload.mass, task.payload.com) if task.payload.mass > 0 else None
    urdf_path = write_urdf(design, catalog, root, name, base, payload)
    doc = design_document(design, catalog, task)
    (root / "design.json").write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    report = {"evaluation": evaluation.to_json(), "search": search_summary or {}}
    (root / "report.json").write_text(json.dumps(report, indent=1, ensure_ascii=False) + "\n")
    nq = design.dof(catalog)
    with open(root / "trajectory.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["trajectory", "frame", "t", *[f"joint_{k + 1}" for k in range(nq)]])
        writer.writerows(joint_table(evaluation))
    description = f"Arm designed by armsynth for task {task.name}: {doc['one_line']}"
    (root / "package.xml").write_text(PACKAGE_XML.format(name=name, description=description))
    (root / "README.md").write_text(_readme(name, urdf_path.name, doc, evaluation))
    return root


def _readme(name: str, urdf: str, doc: dict[str, Any], evaluation: Evaluation) -> str:
    bom = "\n".join(
        f"| {r['part']} | {r['count']} | {r['unit_price']:g} | {r['price']:g} |"
        for r in doc["bill_of_materials"]
    )
    verdict = "does the task" if evaluation.ok else "does NOT do the task: see report.json"
    return f"""# {name}

An arm designed by armsynth for task `{doc["name"]}`: {doc["dof"]} joints, {verdict}.

    {doc["one_line"]}

## Files

- `urdf/{urdf}`: the arm (ROS-Industrial names: `base_link`, `joint_1`..`joint_{doc["dof"]}`,
  `flange`, `tool0`); the root link `world` is the task's frame, the arm's base stands
  at the task's base pose.
- `trajectory.csv`: joint values (rad) that put `tool0` on the task's frames, one row a
  frame, per trajectory.
- `design.json`: parts in order, connections, bill of materials; `report.json`: the
  evaluation (errors, clearances, torques).

## Loading

Pinocchio (the package's parent directory resolves `package://{name}/...` meshes):

    import pinocchio as pin
    model = pin.buildModelFromUrdf("{name}/urdf/{urdf}")
    geometry = pin.buildGeomFromUrdf(model, "{name}/urdf/{urdf}", pin.COLLISION,
                                     package_dirs=["."])

yourdfpy:

    import yourdfpy
    robot = yourdfpy.URDF.load("{name}/urdf/{urdf}")

## Bill of materials ({doc["currency"]}, placeholder prices)

| part | count | unit price | price |
|---|---|---|---|
{bom}

Total: {doc["total_price"]:g} {doc["currency"]}.
"""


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
    """The ROS package name for a task's arm."""
    return f"{safe_name(task.name).lower() or 'task'}_arm"
