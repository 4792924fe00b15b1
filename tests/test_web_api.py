"""The routes the web app needs, in process: a package's files one by one (never a
path outside it), a job's task and report, the examples, the catalog's shapes, meshes
and kits, and the app's own files (same origin, with their security policy)."""

from __future__ import annotations

import hashlib
import json
import re
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from service.app import create_app
from service.routes.web import WEB
from service.settings import Settings
from tests.helpers import ROOT, run_queued_jobs

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
VENDOR = WEB / "vendor"


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[TestClient, str, str]]:
    """A client, a job that succeeded (the 1-DoF arc) and one that failed (no design:
    its only frame is out of any arm's reach)."""
    data = tmp_path_factory.mktemp("web") / "data"
    far = {
        **ARC,
        "name": "far",
        "trajectories": [{"name": "far", "frames": [{"xyz": [3, 0, 0.3]}]}],
    }
    with TestClient(create_app(Settings(data_dir=str(data))), base_url="http://localhost") as c:
        ids = []
        for task in (ARC, far):
            r = c.post("/v1/jobs", json={"task": task, "options": {"time_limit": 10}})
            assert r.status_code == 202, r.text
            ids.append(r.json()["id"])
        run_queued_jobs(data)
        yield c, ids[0], ids[1]


@pytest.mark.slow
def test_a_package_s_files_are_listed_and_served_one_by_one(
    served: tuple[TestClient, str, str],
) -> None:
    """Each listed file comes back as in the zip, with its media type."""
    client, done, _ = served
    files = client.get(f"/v1/jobs/{done}/package/files").json()["files"]
    archive = zipfile.ZipFile(
        __import__("io").BytesIO(client.get(f"/v1/jobs/{done}/package").content)
    )
    top = archive.namelist()[0].split("/")[0]
    assert sorted(files) == sorted(
        n.split("/", 1)[1] for n in archive.namelist() if not n.endswith("/")
    )
    urdf = client.get(f"/v1/jobs/{done}/package/files/urdf/{top}.urdf")
    assert (urdf.status_code, urdf.headers["content-type"], urdf.content) == (
        200,
        "application/xml",
        archive.read(f"{top}/urdf/{top}.urdf"),
    )


@pytest.mark.parametrize(
    "path",
    # (dots percent-encoded: the client would resolve them before sending, curl
    # --path-as-is would not)
    [
        "%2E%2E/armsynth.db",
        "urdf/%2E%2E/%2E%2E/x",
        "/etc/passwd",
        "urdf//x.urdf",
        "%2E/README.md",
        "a%5Cb",
    ],
)
def test_a_path_outside_the_package_is_a_422_naming_it(
    served: tuple[TestClient, str, str], path: str
) -> None:
    client, done, _ = served
    r = client.get(f"/v1/jobs/{done}/package/files/{path}")
    assert (r.status_code, [e["field"] for e in r.json().get("errors", [])]) == (422, ["path"])


def test_a_file_the_package_does_not_have_is_a_404(served: tuple[TestClient, str, str]) -> None:
    client, done, _ = served
    assert client.get(f"/v1/jobs/{done}/package/files/urdf/none.urdf").status_code == 404


def test_a_job_s_task_is_served_as_stored(served: tuple[TestClient, str, str]) -> None:
    """The submitted task with its defaults filled in."""
    client, done, _ = served
    defaults = {
        "obstacles": [],
        "payload": {"mass": 0.0, "com": [0.0, 0.0, 0.0]},
        "order": "as_listed",
    }
    assert client.get(f"/v1/jobs/{done}/task").json() == ARC | defaults


def test_a_failed_job_s_report_names_its_closest_design_and_the_frames_it_misses(
    served: tuple[TestClient, str, str],
) -> None:
    """No design: the report carries the closest partial design and its evaluation,
    where the one frame is not reached."""
    client, _, failed = served
    report = client.get(f"/v1/jobs/{failed}/report").json()
    frames = report["closest"]["evaluation"]["trajectories"][0]["frames"]
    assert report["closest"]["design"].startswith("base-plate") and [
        f["reached"] for f in frames
    ] == [False]


def test_the_examples_are_listed_and_served(served: tuple[TestClient, str, str]) -> None:
    client, _, _ = served
    names = [x["name"] for x in client.get("/v1/examples").json()]
    assert names == [
        "arc-1dof",
        "machine-tending",
        "pick-place",
        "two-seam-weld",
        "weld-seam",
        "window-seal",
    ]
    assert client.get("/v1/examples/arc-1dof").json() == ARC
    assert client.get("/v1/examples/nope").status_code == 404


def test_a_part_s_shapes_and_meshes_are_served(served: tuple[TestClient, str, str]) -> None:
    """The welding torch has a mesh shape whose URL gives its STL file."""
    client, _, _ = served
    torch = client.get("/v1/catalogs/hebi-x/parts/welding-torch").json()
    meshes = [g for g in torch["geometry"] if g["shape"] == "mesh"]
    stl = client.get(meshes[0]["url"])
    expected = (
        ROOT / "parts_catalog" / "hebi-x" / "meshes" / "welding-torch-neck.stl"
    ).read_bytes()
    assert (stl.status_code, stl.content) == (200, expected)
    assert client.get("/v1/catalogs/hebi-x/parts/welding-torch/meshes/99").status_code == 404


def test_the_kits_are_listed_with_their_designs(served: tuple[TestClient, str, str]) -> None:
    client, _, _ = served
    kits = {k["name"]: k["design"] for k in client.get("/v1/catalogs/hebi-x/kits").json()}
    assert sorted(kits) == ["A-2084-01", "A-2085-03", "A-2085-04", "A-2085-05", "A-2085-06"]
    assert (
        kits["A-2085-03"]
        == "base-plate > X5-4 > X5HeavyRightOutside > X5-9 > link(0.325, π) > X5-4 > gripper"
    )


def test_the_app_is_served_at_the_root_with_its_security_policy(
    served: tuple[TestClient, str, str],
) -> None:
    """/ and /web/… answer with a policy that allows this origin only."""
    client, _, _ = served
    for path in ("/", "/web/app.js", "/web/vendor/three/build/three.module.js"):
        r = client.get(path)
        assert (r.status_code, r.headers["content-security-policy"].split(";")[0]) == (
            200,
            "default-src 'self'",
        )


# classic scripts, not modules: Swagger UI's bundle (its text quotes import statements of
# the sources it bundles) and the /docs page's script that starts it
CLASSIC = {"vendor/swagger-ui-dist/swagger-ui-bundle.js", "docs.js"}


def _modules() -> list[Path]:
    """The web app's ES modules."""
    return sorted(p for p in WEB.rglob("*.js") if p.relative_to(WEB).as_posix() not in CLASSIC)


def test_every_import_of_the_app_names_a_file_it_ships() -> None:
    """No bare specifier, no URL: each import is a relative path to a file in web/."""
    pattern = re.compile(
        r"""(?:import|export)\s[^'"]*?\sfrom\s*['"]([^'"]+)['"]|import\(\s*['"]([^'"]+)['"]"""
    )
    missing = []
    for module in _modules():
        for m in pattern.finditer(module.read_text(encoding="utf-8")):
            spec = m.group(1) or m.group(2)
            if not spec.startswith(".") or not (module.parent / spec).resolve().is_file():
                missing.append(f"{module.relative_to(WEB)}: {spec}")
    assert missing == []


def test_the_vendored_files_are_those_the_lock_pins() -> None:
    """MANIFEST.json lists every vendored file with its hash, and the versions match
    frontend/package-lock.json (rebuild with scripts/vendor_web.py)."""
    manifest: dict[str, Any] = json.loads((VENDOR / "MANIFEST.json").read_text())
    on_disk = {
        p.relative_to(VENDOR).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in VENDOR.rglob("*")
        if p.is_file() and p.name != "MANIFEST.json"
    }
    lock = json.loads((ROOT / "frontend" / "package-lock.json").read_text())
    locked = {n: lock["packages"][f"node_modules/{n}"]["version"] for n in manifest["versions"]}
    assert (on_disk, manifest["versions"]) == (manifest["files"], locked)
