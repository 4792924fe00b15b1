"""Tenants' own catalogs: pushed as zips, checked, kept as versions in the database (both
backends), seen by their tenant only, named by jobs, run by a real worker, pulled back."""

from __future__ import annotations

import io
import json
import shutil
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from core.errors import InvalidCatalog
from core.model.catalog import content_version, get_catalog
from core.model.catalog_archive import ArchiveLimits, pack_catalog, unpack_catalog
from core.model.stl import box_triangles, write_stl
from jobs.catalogs import CatalogQuota, CatalogRefused, CatalogStore, UnknownTenantCatalog
from jobs.db import make_engine
from jobs.queue import NewJob, Queue
from parts_catalog import CATALOGS_DIR
from service.app import create_app
from service.settings import Settings
from tests.helpers import ROOT, armsynth
from tests.test_e2e import Service, _call

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
ZIP = {"Content-Type": "application/zip"}


def _torch(part_id: str = "acme-torch", price: float = 1800.0) -> dict[str, Any]:
    """The shipped welding torch under another id and price, its neck mesh its own."""
    shipped = json.loads((CATALOGS_DIR / "hebi-x" / "end_effectors.json").read_text())
    torch = next(p for p in shipped["parts"] if p["id"] == "welding-torch")
    return {**torch, "id": part_id, "name": "ACME torch", "price": price}


def acme_catalog(root: Path, **header: Any) -> Path:
    """A catalog extending hebi-x with one torch of its own (a mesh in its directory)."""
    root.mkdir(parents=True)
    (root / "meshes").mkdir()
    neck = CATALOGS_DIR / "hebi-x" / "meshes" / "welding-torch-neck.stl"
    shutil.copy(neck, root / "meshes" / "welding-torch-neck.stl")
    catalog = {"name": "acme-cell", "description": "our torch", "extends": "hebi-x"}
    (root / "catalog.json").write_text(json.dumps(catalog | header))
    (root / "acme_tools.json").write_text(json.dumps({"parts": [_torch()]}))
    return root


def _zip(files: dict[str, bytes]) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    return out.getvalue()


def _acme_files(**part: Any) -> dict[str, bytes]:
    return {
        "catalog.json": json.dumps({"name": "acme-cell", "extends": "hebi-x"}).encode(),
        "acme_tools.json": json.dumps({"parts": [{**_torch(), **part}]}).encode(),
        "meshes/welding-torch-neck.stl": (
            CATALOGS_DIR / "hebi-x" / "meshes" / "welding-torch-neck.stl"
        ).read_bytes(),
    }


def _problems(data: bytes, tmp_path: Path, limits: ArchiveLimits | None = None) -> list[str]:
    with pytest.raises(InvalidCatalog) as caught:
        unpack_catalog(data, tmp_path / "unpacked", limits or ArchiveLimits())
    return [str(p) for p in caught.value.problems]


def test_a_packed_catalog_unpacks_to_its_version(tmp_path: Path) -> None:
    """Packing is repeatable (the same bytes twice) and the unpacked catalog has the
    directory's content version, its own part and the shipped catalog's."""
    root = acme_catalog(tmp_path / "acme")
    first, second = pack_catalog(root), pack_catalog(root)
    catalog = unpack_catalog(first, tmp_path / "unpacked", ArchiveLimits())
    assert (first == second, catalog.version, catalog.part("acme-torch").price) == (
        True,
        content_version(root),
        1800.0,
    )
    assert "welding-torch" in catalog.parts


def test_a_catalog_in_a_top_folder_unpacks_as_at_the_top(tmp_path: Path) -> None:
    """A zip of the folder itself (acme/catalog.json …) is the same catalog."""
    files = {f"acme/{name}": data for name, data in _acme_files().items()}
    flat = unpack_catalog(_zip(_acme_files()), tmp_path / "a", ArchiveLimits())
    nested = unpack_catalog(_zip(files), tmp_path / "b", ArchiveLimits())
    assert nested.version == flat.version


def test_a_bad_part_field_is_named_by_file_part_and_field(tmp_path: Path) -> None:
    """A negative mass: the problem names acme_tools.json, the part and mass_kg."""
    problems = _problems(_zip(_acme_files(mass_kg=-1.0)), tmp_path)
    assert problems == [
        "acme_tools.json:part acme-torch:mass_kg: Input should be greater than or equal to 0"
    ]


def test_a_path_outside_the_catalog_is_refused(tmp_path: Path) -> None:
    """An entry ``../evil.json`` is refused by name and nothing is written outside."""
    problems = _problems(_zip({**_acme_files(), "../evil.json": b"{}"}), tmp_path)
    assert (problems, (tmp_path / "evil.json").exists()) == (
        ["../evil.json: a path outside the catalog"],
        False,
    )


def test_a_mesh_outside_the_catalog_is_refused(tmp_path: Path) -> None:
    """A part whose mesh points out of the catalog's directory is refused by field."""
    geometry = [{"mesh": {"file": "../" * 40 + "etc/hostname"}}]
    problems = _problems(_zip(_acme_files(geometry=geometry)), tmp_path)
    assert problems == ["part acme-torch:geometry.0.mesh.file: a file outside the catalog"]


def test_extending_anything_but_a_shipped_catalog_is_refused(tmp_path: Path) -> None:
    """``extends`` a directory beside it: an uploaded catalog has none."""
    files = {**_acme_files(), "catalog.json": b'{"name": "acme-cell", "extends": "../base"}'}
    problems = _problems(_zip(files), tmp_path)
    assert problems == ["catalog.json:extends: no catalog '../base' to extend"]


def test_a_shipped_catalogs_name_is_refused(tmp_path: Path) -> None:
    """A catalog named hebi-x would shadow the shipped one."""
    files = {**_acme_files(), "catalog.json": b'{"name": "hebi-x", "extends": "hebi-x"}'}
    assert _problems(_zip(files), tmp_path) == [
        "catalog.json:name: 'hebi-x' is a shipped catalog's name: give yours another"
    ]


def test_mesh_triangles_past_the_bound_are_refused(tmp_path: Path) -> None:
    """The triangles of all meshes count against ``max_triangles``."""
    files = {**_acme_files(), "meshes/welding-torch-neck.stl": write_stl(box_triangles((1, 1, 1)))}
    problems = _problems(_zip(files), tmp_path, ArchiveLimits(max_triangles=11))
    assert problems == ["meshes: 12 mesh triangles in all; at most 11"]


def test_a_file_that_unpacks_past_its_stated_size_is_refused(tmp_path: Path) -> None:
    """Unpacked bytes are bounded by what the zip says, checked in all."""
    big = {**_acme_files(), "padding.bin": b"\0" * 5000}
    problems = _problems(_zip(big), tmp_path, ArchiveLimits(max_unpacked_bytes=4096))
    assert (
        len(problems) == 1 and problems[0].startswith("archive: ") and "at most 4096" in problems[0]
    )


def test_a_kit_of_unknown_parts_is_refused_by_file(tmp_path: Path) -> None:
    """kits/*.json must be designs of the catalog's parts."""
    kit = {"name": "ours", "parts": [{"part": "no-such-part"}]}
    files = {**_acme_files(), "kits/ours.json": json.dumps(kit).encode()}
    (problem,) = _problems(_zip(files), tmp_path)
    assert problem.startswith("kits/ours.json:parts.0.part: ")


def test_not_a_zip_is_refused(tmp_path: Path) -> None:
    assert _problems(b"PK not really", tmp_path) == [
        "archive: not a readable zip: File is not a zip file"
    ]


@pytest.fixture
def store(database_url: str, tmp_path: Path) -> Iterator[CatalogStore]:
    engine = make_engine(database_url)
    yield CatalogStore(engine, tmp_path / "cache", quota=CatalogQuota(max_versions=3))
    engine.dispose()


@pytest.mark.slow  # (PostgreSQL)
def test_the_store_keeps_versions_per_tenant_on_both_backends(
    store: CatalogStore, tmp_path: Path
) -> None:
    """Two versions of one name: the newest resolves by name, the older by version; the
    same content again is the version stored; another tenant sees neither."""
    older, new_older = store.push("acme", _zip(_acme_files(price=1700.0)))
    newer, _ = store.push("acme", _zip(_acme_files()))
    again, new_again = store.push("acme", _zip(_acme_files()))
    assert (new_older, new_again, again.version) == (True, False, newer.version)
    assert [v.version for v in store.versions("acme", "acme-cell")] == [
        newer.version,
        older.version,
    ]
    by_name = store.resolve("acme", "acme-cell").load()
    by_version = store.resolve("acme", "acme-cell", older.version).load()
    assert (by_name.part("acme-torch").price, by_version.part("acme-torch").price) == (
        1800.0,
        1700.0,
    )
    with pytest.raises(UnknownTenantCatalog):
        store.resolve("other", "acme-cell")


@pytest.mark.slow  # (PostgreSQL)
def test_a_tenant_past_its_quota_is_refused(store: CatalogStore) -> None:
    """The fourth version of a tenant with a quota of 3 is refused; another's is not."""
    for price in (1.0, 2.0, 3.0):
        store.push("acme", _zip(_acme_files(price=price)))
    with pytest.raises(CatalogRefused, match="stores 3 catalog versions"):
        store.push("acme", _zip(_acme_files(price=4.0)))
    assert store.push("other", _zip(_acme_files(price=4.0)))[1]


@pytest.mark.slow  # (PostgreSQL)
def test_a_version_a_queued_job_uses_is_not_deleted(store: CatalogStore) -> None:
    """DELETE of a version a queued job names is refused naming the job; once the job
    is cancelled the version goes, and the other version stays."""
    used, _ = store.push("acme", _zip(_acme_files(price=1.0)))
    other, _ = store.push("acme", _zip(_acme_files(price=2.0)))
    queue = Queue(store.engine)
    job = queue.enqueue(
        NewJob("acme-cell", "{}", "{}", "t", None, "h", tenant="acme", catalog_version=used.version)
    )[0]
    with pytest.raises(CatalogRefused) as refused:
        store.delete("acme", "acme-cell", used.version)
    queue.cancel(job.id)
    deleted = store.delete("acme", "acme-cell", used.version)
    assert (refused.value.jobs, [d.version for d in deleted]) == ((job.id,), [used.version])
    assert [v.version for v in store.versions("acme")] == [other.version]


@pytest.fixture
def keyed(tmp_path: Path) -> Iterator[tuple[TestClient, dict[str, str], dict[str, str]]]:
    """A server with keys for tenants acme and rival: the client and each one's headers."""
    settings = Settings(
        data_dir=str(tmp_path / "data"), max_catalog_bytes=200_000, max_time_limit_s=120
    )
    app = create_app(settings)
    acme, rival = app.state.queue.keys.create("acme"), app.state.queue.keys.create("rival")
    with TestClient(app, base_url="http://localhost") as client:
        yield (
            client,
            {"Authorization": f"Bearer {acme}"},
            {"Authorization": f"Bearer {rival}"},
        )


def test_a_pushed_catalog_is_its_tenants_only(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]], tmp_path: Path
) -> None:
    """POST /v1/catalogs answers 201 with the version; acme's list shows it after the
    shipped ones, rival's and a keyless one do not, and rival's read is a 404."""
    client, acme, rival = keyed
    data = pack_catalog(acme_catalog(tmp_path / "acme"))
    pushed = client.post("/v1/catalogs", content=data, headers=acme | ZIP)
    assert (pushed.status_code, pushed.json()["version"]) == (
        201,
        content_version(tmp_path / "acme"),
    )
    names = {
        who: [(c["name"], c["source"]) for c in client.get("/v1/catalogs", headers=h).json()]
        for who, h in (("acme", acme), ("rival", rival), ("none", {}))
    }
    shipped = [("hebi-x", "shipped"), ("hebi-x-cut", "shipped"), ("tiny", "shipped")]
    assert names == {
        "acme": [*shipped, ("acme-cell", "tenant")],
        "rival": shipped,
        "none": shipped,
    }
    assert client.get("/v1/catalogs/acme-cell", headers=rival).status_code == 404


def test_the_same_catalog_pushed_again_is_a_200_of_that_version(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]], tmp_path: Path
) -> None:
    client, acme, _ = keyed
    data = pack_catalog(acme_catalog(tmp_path / "acme"))
    first = client.post("/v1/catalogs", content=data, headers=acme | ZIP)
    second = client.post("/v1/catalogs", content=data, headers=acme | ZIP)
    assert (second.status_code, second.json()["version"]) == (200, first.json()["version"])


def test_a_bad_catalog_is_a_422_naming_file_part_and_field(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]],
) -> None:
    client, acme, _ = keyed
    r = client.post("/v1/catalogs", content=_zip(_acme_files(price=-5)), headers=acme | ZIP)
    assert (r.status_code, r.headers["content-type"], [e["field"] for e in r.json()["errors"]]) == (
        422,
        "application/problem+json",
        ["acme_tools.json:part acme-torch:price"],
    )


def test_a_catalog_past_the_size_bound_is_a_413(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]],
) -> None:
    client, acme, _ = keyed
    files = {**_acme_files(), "big.bin": bytes(range(256)) * 1000}
    r = client.post("/v1/catalogs", content=_zip(files), headers=acme | ZIP)
    assert (r.status_code, r.json()["detail"]) == (413, "the request body is over 200000 bytes")


def test_a_push_that_is_not_a_zip_is_a_415(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]],
) -> None:
    client, acme, _ = keyed
    r = client.post("/v1/catalogs", json={"name": "x"}, headers=acme)
    assert r.status_code == 415


def test_a_job_records_the_version_of_the_catalog_it_names(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]], tmp_path: Path
) -> None:
    """A job naming acme-cell runs on its newest version; {name, version} of an unknown
    version is a 422 naming catalog.version; rival cannot name acme's catalog."""
    client, acme, rival = keyed
    data = pack_catalog(acme_catalog(tmp_path / "acme"))
    version = client.post("/v1/catalogs", content=data, headers=acme | ZIP).json()["version"]
    task = {**ARC, "end_effector": "acme-torch"}
    job = client.post("/v1/jobs", json={"task": task, "catalog": "acme-cell"}, headers=acme)
    unknown = client.post(
        "/v1/jobs",
        json={"task": task, "catalog": {"name": "acme-cell", "version": "0" * 16}},
        headers=acme,
    )
    stranger = client.post("/v1/jobs", json={"task": task, "catalog": "acme-cell"}, headers=rival)
    assert (job.status_code, job.json()["catalog"], job.json()["catalog_version"]) == (
        202,
        "acme-cell",
        version,
    )
    assert [e["field"] for e in unknown.json()["errors"]] == ["catalog.version"]
    assert [e["field"] for e in stranger.json()["errors"]] == ["catalog"]


def test_a_catalog_in_use_answers_409_to_delete_then_204_once_the_job_ended(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]], tmp_path: Path
) -> None:
    client, acme, _ = keyed
    data = pack_catalog(acme_catalog(tmp_path / "acme"))
    client.post("/v1/catalogs", content=data, headers=acme | ZIP)
    task = {**ARC, "end_effector": "acme-torch"}
    job = client.post("/v1/jobs", json={"task": task, "catalog": "acme-cell"}, headers=acme).json()
    refused = client.delete("/v1/catalogs/acme-cell", headers=acme)
    client.post(f"/v1/jobs/{job['id']}/cancel", headers=acme)
    deleted = client.delete("/v1/catalogs/acme-cell", headers=acme)
    gone = client.get("/v1/catalogs/acme-cell", headers=acme)
    assert (refused.status_code, job["id"] in refused.json()["detail"]) == (409, True)
    assert (deleted.status_code, gone.status_code) == (204, 404)


def test_a_shipped_catalog_cannot_be_deleted(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]],
) -> None:
    client, acme, _ = keyed
    assert client.delete("/v1/catalogs/hebi-x", headers=acme).status_code == 409


def test_a_tenant_catalogs_parts_and_meshes_are_served_at_its_version(
    keyed: tuple[TestClient, dict[str, str], dict[str, str]], tmp_path: Path
) -> None:
    """The detail lists the torch; its mesh URL carries the version and serves the STL."""
    client, acme, _ = keyed
    root = acme_catalog(tmp_path / "acme")
    client.post("/v1/catalogs", content=pack_catalog(root), headers=acme | ZIP)
    detail = client.get("/v1/catalogs/acme-cell", headers=acme).json()
    torch = next(p for p in detail["parts"] if p["id"] == "acme-torch")
    url = torch["geometry"][1]["url"]
    mesh = client.get(url, headers=acme)
    assert url.endswith(f"?version={content_version(root)}")
    assert mesh.content == (root / "meshes" / "welding-torch-neck.stl").read_bytes()


@pytest.mark.slow
def test_a_job_on_a_pushed_catalog_runs_in_a_real_worker_and_pulls_back(
    service: Service, tmp_path: Path
) -> None:
    """`armsynth catalog push` to a real server, a job on it run by a worker process:
    the package's design records the catalog's version and carries its torch's mesh;
    `armsynth catalog pull` unpacks a directory of the same version."""
    root = acme_catalog(tmp_path / "acme")
    pushed = armsynth("catalog", "push", str(root), "--url", service.url)
    status, job = _call(
        f"{service.url}/v1/jobs",
        "POST",
        {"task": {**ARC, "end_effector": "acme-torch"}, "catalog": "acme-cell",
         "options": {"time_limit": 60}},
    )  # fmt: skip
    assert (pushed.returncode, status) == (0, 202), pushed.stderr
    service.start_workers(1)
    ended = service.wait(job["id"], lambda j: j["status"] in ("succeeded", "failed"))
    status, raw = _call(f"{service.url}/v1/jobs/{job['id']}/package")
    package = zipfile.ZipFile(io.BytesIO(raw))
    design = json.loads(
        next(package.read(n) for n in package.namelist() if n.endswith("design.json"))
    )
    meshes = [n for n in package.namelist() if "/meshes/acme_torch_" in n]
    pulled = armsynth("catalog", "pull", "acme-cell", "--out", str(tmp_path / "pulled"),
                      "--url", service.url)  # fmt: skip
    assert (ended["status"], design["catalog"], design["catalog_version"]) == (
        "succeeded",
        "acme-cell",
        content_version(root),
    )
    assert (len(meshes), pulled.returncode) == (1, 0)
    assert get_catalog(str(tmp_path / "pulled" / "acme-cell")).version == content_version(root)
