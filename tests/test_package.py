"""The package of a found design, checked by loading its files."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from core.catalog import Catalog
from core.package import write_package, zip_package
from core.search import SearchOptions, search
from core.targets import resolve_task
from core.task import parse_task
from tests.helpers import ROOT

WELD = ROOT / "examples" / "weld-seam.json"


@pytest.fixture(scope="module")
def package(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from core.catalog import get_catalog

    hebi = get_catalog("hebi-x")
    task = parse_task(json.loads(WELD.read_text()))
    result = search(task, hebi, SearchOptions(time_limit_s=60))
    assert result.design is not None and result.evaluation is not None
    return write_package(
        tmp_path_factory.mktemp("pkg") / "weld_arm",
        result.design,
        hebi,
        task,
        result.evaluation,
        {"status": str(result.status)},
    )


def test_the_package_has_every_file(package: Path) -> None:
    """package.xml, the URDF, design.json, trajectory.csv, report.json, README.md."""
    names = {str(p.relative_to(package)) for p in package.rglob("*") if p.is_file()}
    assert {
        "package.xml",
        "urdf/weld_arm.urdf",
        "design.json",
        "trajectory.csv",
        "report.json",
        "README.md",
        "meshes/welding_torch_0.stl",
    } <= names


def test_following_the_csv_puts_tool0_on_the_task_frames(package: Path) -> None:
    """Pinocchio and yourdfpy, fed trajectory.csv, put tool0 within the task's tolerance."""
    task = parse_task(json.loads(WELD.read_text()))
    targets = resolve_task(task)[0]
    urdf = package / "urdf" / "weld_arm.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    robot = yourdfpy.URDF.load(str(urdf))
    with (package / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(targets)
    tool = model.getFrameId("tool0")
    for row, target in zip(rows, targets.tool_in_world, strict=True):
        q = np.array([float(row[f"joint_{k + 1}"]) for k in range(model.nq)])
        assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit)
        pin.framesForwardKinematics(model, data, q)
        placed = data.oMf[tool].homogeneous
        robot.update_cfg(q)
        np.testing.assert_allclose(robot.get_transform("tool0", "world"), placed, atol=1e-9)
        assert np.linalg.norm(placed[:3, 3] - target[:3, 3]) <= task.tolerance.position
        z_angle = np.arccos(np.clip(placed[:3, 2] @ target[:3, 2], -1, 1))  # free axis z
        assert z_angle <= task.tolerance.orientation


def test_design_json_has_a_bill_of_materials(package: Path, hebi: Catalog) -> None:
    """The bill of materials counts every part of the design and prices it."""
    doc = json.loads((package / "design.json").read_text())
    assert sum(r["count"] for r in doc["bill_of_materials"]) == len(doc["parts"])
    assert doc["total_price"] == pytest.approx(
        sum(hebi.part(p["part"]).price for p in doc["parts"])
    )


def test_the_zip_holds_the_package_folder(package: Path, tmp_path: Path) -> None:
    """zip_package puts the package folder at the top of the archive."""
    archive = zip_package(package, tmp_path / "arm.zip")
    names = zipfile.ZipFile(archive).namelist()
    assert "weld_arm/urdf/weld_arm.urdf" in names and "weld_arm/trajectory.csv" in names


def test_armsynth_design_writes_the_package_and_exits_0(tmp_path: Path) -> None:
    """armsynth design on the arc example: exit 0, one-line design, package on disk."""
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "service.cli",
            "design",
            str(ROOT / "examples" / "arc-1dof.json"),
            "--out",
            str(tmp_path),
            "--time-limit",
            "30",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "base-plate > X5-1 > welding-torch" in result.stdout
    assert (tmp_path / "arc_1dof_arm" / "urdf" / "arc_1dof_arm.urdf").is_file()


def test_armsynth_design_exits_2_on_a_bad_epsilon(tmp_path: Path) -> None:
    """A negative epsilon is a bad input, said plainly."""
    result = subprocess.run(
        [sys.executable, "-m", "service.cli", "design", str(WELD), "--epsilon", "-1"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
        check=False,
    )
    assert result.returncode == 2 and "epsilon" in result.stderr


def test_armsynth_design_exits_1_when_no_design_is_found(tmp_path: Path) -> None:
    """A frame 10 m away: exit 1, and the frame is named."""
    task = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
    task["trajectories"][0]["frames"][4] = {"xyz": [10.0, 0.0, 0.3]}
    path = tmp_path / "far.json"
    path.write_text(json.dumps(task))
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "service.cli",
            "design",
            str(path),
            "--out",
            str(tmp_path),
            "--time-limit",
            "20",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert result.returncode == 1
    assert "frames 4 of 'boss-weld' are beyond the reach" in result.stdout
