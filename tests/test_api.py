"""The HTTP API in process (TestClient): every route and its errors."""

from __future__ import annotations

import base64
import io
import json
import os
import signal
import subprocess
import threading
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import psycopg
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine
from sqlalchemy.exc import DBAPIError

from bench.postgres import TempPostgres
from core.model.catalog import get_catalog
from service.app import create_app
from service.problems import transient
from service.settings import Settings
from tests.helpers import ROOT, run_queued_jobs

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
KIT_03 = json.loads((ROOT / "parts_catalog" / "hebi-x" / "kits" / "A-2085-03.json").read_text())


@pytest.fixture
def data_dir(tmp_path: Path) -> Path:
    return tmp_path / "data"


@pytest.fixture
def client(data_dir: Path) -> Iterator[TestClient]:
    settings = Settings(data_dir=str(data_dir), max_body_bytes=200_000, max_time_limit_s=120)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        yield c


def _submit(client: TestClient, task: dict[str, Any] | None = None, **options: Any) -> Any:
    r = client.post(
        "/v1/jobs", json={"task": task or ARC, "options": {"time_limit": 20, **options}}
    )
    assert r.status_code == 202, r.text
    return r


def _fields(r: Any) -> list[str]:
    assert r.headers["content-type"] == "application/problem+json"
    return [e["field"] for e in r.json().get("errors", [])]


def test_submitting_a_job_answers_202_with_its_location(client: TestClient) -> None:
    """POST /v1/jobs queues the job and points at it."""
    r = _submit(client)
    job = r.json()
    assert job["status"] == "queued" and r.headers["location"] == f"/v1/jobs/{job['id']}"


def test_an_idempotency_key_returns_the_same_job(client: TestClient) -> None:
    """The same key and body give the same job, marked as replayed."""
    body = {"task": ARC, "options": {"time_limit": 20}}
    a = client.post("/v1/jobs", json=body, headers={"Idempotency-Key": "k1"})
    b = client.post("/v1/jobs", json=body, headers={"Idempotency-Key": "k1"})
    assert a.json()["id"] == b.json()["id"] and b.headers["idempotent-replayed"] == "true"
    assert len(client.get("/v1/jobs").json()["items"]) == 1


def test_an_idempotency_key_with_another_body_is_refused(client: TestClient) -> None:
    """Reusing a key for a different body is a 422 naming the header."""
    client.post("/v1/jobs", json={"task": ARC}, headers={"Idempotency-Key": "k2"})
    r = client.post(
        "/v1/jobs", json={"task": ARC, "options": {"seed": 3}}, headers={"Idempotency-Key": "k2"}
    )
    assert r.status_code == 422 and _fields(r) == ["Idempotency-Key"]


def test_polling_with_the_etag_gives_304_until_the_job_changes(client: TestClient) -> None:
    """If-None-Match with the current ETag: 304; after a cancel: 200 with a new ETag."""
    url = _submit(client).headers["location"]
    first = client.get(url)
    assert client.get(url, headers={"If-None-Match": first.headers["etag"]}).status_code == 304
    client.post(f"{url}/cancel")
    changed = client.get(url, headers={"If-None-Match": first.headers["etag"]})
    assert changed.status_code == 200 and changed.headers["etag"] != first.headers["etag"]


def test_an_unknown_job_is_a_404_problem(client: TestClient) -> None:
    """GET of a job that does not exist: 404 problem+json."""
    r = client.get("/v1/jobs/nope")
    assert r.status_code == 404 and r.headers["content-type"] == "application/problem+json"


def test_jobs_are_listed_newest_first_across_pages(client: TestClient) -> None:
    """Five jobs, pages of two: all five, newest first, no repeats."""
    ids = [_submit(client, seed=i).json()["id"] for i in range(5)]
    seen: list[str] = []
    cursor = None
    while True:
        params: dict[str, Any] = {"limit": 2} | ({"cursor": cursor} if cursor else {})
        page = client.get("/v1/jobs", params=params).json()
        seen += [j["id"] for j in page["items"]]
        cursor = page["next_cursor"]
        if cursor is None:
            break
    assert seen == list(reversed(ids))


def test_the_list_filters_by_status(client: TestClient) -> None:
    """?status=cancelled lists only the cancelled job, ?status=queued only the other."""
    keep = _submit(client).json()["id"]
    gone = _submit(client, seed=1).json()["id"]
    client.post(f"/v1/jobs/{gone}/cancel")
    cancelled = client.get("/v1/jobs", params={"status": "cancelled"}).json()["items"]
    queued = client.get("/v1/jobs", params={"status": "queued"}).json()["items"]
    assert [j["id"] for j in cancelled] == [gone]
    assert [j["id"] for j in queued] == [keep]


def test_a_bad_cursor_or_status_is_a_422(client: TestClient) -> None:
    """A cursor not made by the API, or an unknown status, names the parameter."""
    assert _fields(client.get("/v1/jobs", params={"cursor": "xx"})) == ["cursor"]
    assert _fields(client.get("/v1/jobs", params={"status": "done"})) == ["status"]


@pytest.mark.parametrize("created", ["nan", "1e999", "-inf"])
def test_a_cursor_at_a_time_that_is_not_finite_is_a_422(client: TestClient, created: str) -> None:
    cursor = base64.urlsafe_b64encode(f"{created}|x".encode()).decode()
    assert _fields(client.get("/v1/jobs", params={"cursor": cursor})) == ["cursor"]


def test_cancelling_a_queued_job_ends_it_at_once(client: TestClient) -> None:
    """A queued job cancelled is 'cancelled'; cancelling it again is a 409."""
    url = _submit(client).headers["location"]
    assert client.post(f"{url}/cancel").json()["status"] == "cancelled"
    assert client.post(f"{url}/cancel").status_code == 409


def test_design_and_package_are_409_until_the_job_is_done(client: TestClient) -> None:
    """While queued, both downloads answer 409."""
    url = _submit(client).headers["location"]
    assert client.get(f"{url}/design").status_code == 409
    assert client.get(f"{url}/package").status_code == 409


@pytest.mark.slow
def test_a_finished_job_serves_its_design_and_package(client: TestClient, data_dir: Path) -> None:
    """After a worker runs it: the design JSON and a zip with the URDF."""
    url = _submit(client).headers["location"]
    assert run_queued_jobs(data_dir) == 1
    job = client.get(url).json()
    assert job["status"] == "succeeded"
    assert job["result"]["design"] == "base-plate > X5-1 > welding-torch"
    design = client.get(f"{url}/design").json()
    assert [p["part"] for p in design["parts"]] == ["base-plate", "X5-1", "welding-torch"]
    package = client.get(f"{url}/package")
    assert package.headers["content-type"] == "application/zip"
    names = zipfile.ZipFile(io.BytesIO(package.content)).namelist()
    assert "arc_1dof_arm/urdf/arc_1dof_arm.urdf" in names


def test_the_download_name_carries_no_path_or_quote(client: TestClient, data_dir: Path) -> None:
    """A task named like a path downloads as a plain file name (RFC 6266)."""
    url = _submit(client, {**ARC, "name": '../../etc/cron.d/x"; y'}).headers["location"]
    assert run_queued_jobs(data_dir) == 1
    disposition = client.get(f"{url}/package").headers["content-disposition"]
    job_id = url.rsplit("/", 1)[1]
    assert disposition == f'attachment; filename="etc_cron.d_x_y-{job_id[:8]}.zip"'


def test_a_405_says_which_methods_are_allowed(client: TestClient) -> None:
    """DELETE on the jobs collection is a 405 problem with an Allow header."""
    r = client.delete("/v1/jobs")
    assert (r.status_code, r.headers["allow"]) == (405, "GET, POST")
    assert r.headers["content-type"] == "application/problem+json"


def test_events_stream_the_job_until_it_ends(client: TestClient) -> None:
    """SSE of a cancelled job: one 'job' event then 'end'."""
    url = _submit(client).headers["location"]
    client.post(f"{url}/cancel")
    with client.stream("GET", f"{url}/events") as r:
        text = "".join(r.iter_text())
    assert r.headers["content-type"].startswith("text/event-stream")
    events = [line.split(": ", 1)[1] for line in text.splitlines() if line.startswith("event:")]
    assert events == ["job", "end"]


def test_a_non_unit_quaternion_is_a_422_naming_the_frame(client: TestClient) -> None:
    """The field path runs from task down to the frame."""
    task = {**ARC, "trajectories": [{"frames": [{"xyz": [0, 0, 0], "quat_xyzw": [2, 0, 0, 0]}]}]}
    r = client.post("/v1/jobs", json={"task": task})
    assert r.status_code == 422 and _fields(r) == ["task.trajectories.0.frames.0"]


def test_nan_is_a_422_naming_the_coordinate(client: TestClient) -> None:
    """NaN in a position (JSON extension) is refused at its index."""
    task = {**ARC, "trajectories": [{"frames": [{"xyz": [0, float("nan"), 0]}]}]}
    r = client.post(
        "/v1/jobs", content=json.dumps({"task": task}), headers={"content-type": "application/json"}
    )
    assert r.status_code == 422 and _fields(r) == ["task.trajectories.0.frames.0.xyz.1"]


def test_an_unknown_end_effector_or_catalog_is_named(client: TestClient) -> None:
    """task.end_effector and catalog are named when they do not exist."""
    r = client.post("/v1/jobs", json={"task": {**ARC, "end_effector": "laser"}})
    assert _fields(r) == ["task.end_effector"]
    r = client.post("/v1/jobs", json={"task": ARC, "catalog": "ikea"})
    assert _fields(r) == ["catalog"]


def test_a_catalog_path_is_refused(client: TestClient) -> None:
    """The API takes shipped catalog names only, never a directory on the server."""
    from parts_catalog import CATALOGS_DIR

    r = client.post("/v1/jobs", json={"task": ARC, "catalog": str(CATALOGS_DIR / "hebi-x")})
    assert _fields(r) == ["catalog"]
    r = client.post(
        "/v1/evaluations",
        json={"design": KIT_03, "task": ARC, "catalog": str(CATALOGS_DIR / "tiny")},
    )
    assert _fields(r) == ["catalog"]


def test_limits_are_422s_that_name_the_field(client: TestClient) -> None:
    """A time limit over the maximum and too many frames are refused before queueing."""
    r = client.post("/v1/jobs", json={"task": ARC, "options": {"time_limit": 10_000}})
    assert _fields(r) == ["options.time_limit"]
    many = {
        **ARC,
        "trajectories": [
            {"samples": 2000, "frames": ARC["trajectories"][0]["frames"]},
            {"name": "b", "samples": 2000, "frames": ARC["trajectories"][0]["frames"]},
            {"name": "c", "samples": 2000, "frames": ARC["trajectories"][0]["frames"]},
        ],
    }
    assert _fields(client.post("/v1/jobs", json={"task": many})) == ["task.trajectories"]
    assert client.get("/v1/jobs").json()["items"] == []


def test_a_body_over_the_limit_is_a_413(client: TestClient) -> None:
    """A 300 kB body against a 200 kB limit: 413 problem+json."""
    r = client.post(
        "/v1/jobs",
        content=b"{" + b" " * 300_000 + b"}",
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 413 and r.headers["content-type"] == "application/problem+json"


def test_malformed_json_is_a_422(client: TestClient) -> None:
    """A body that is not JSON is a clear 422, not a 500."""
    r = client.post("/v1/jobs", content=b"{nope", headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"


@pytest.mark.slow
def test_an_evaluation_answers_with_the_verdict(client: TestClient) -> None:
    """POST /v1/evaluations of kit A-2085-03 on the arc task: evaluated, not ok."""
    r = client.post("/v1/evaluations", json={"design": KIT_03, "task": ARC})
    assert r.status_code == 200 and r.json()["ok"] is False
    assert r.json()["reasons"][0]["code"] == "wrong_end_effector"


@pytest.mark.slow
def test_an_evaluation_that_passes_carries_the_timed_motion(client: TestClient) -> None:
    """POST /v1/evaluations of one X5-1 with the torch on the arc: ok, with the motion's
    cycle time, joint_1's figures within its ratings and the simulated run."""
    design = {"parts": ["base-plate", "X5-1", "welding-torch"]}
    r = client.post("/v1/evaluations", json={"design": design, "task": ARC})
    assert r.status_code == 200 and r.json()["ok"] is True
    motion = r.json()["motion"]
    assert motion["cycle_time_s"] > 0 and motion["limiting_joint"] == 1
    (joint,) = motion["joints"]
    assert (joint["part"], joint["within_envelope"], joint["within_rating"]) == ("X5-1", True, True)
    assert motion["simulation"]["within_tolerance"] is True


def test_a_bad_design_in_an_evaluation_names_its_part(client: TestClient) -> None:
    """An actuator straight onto an actuator is refused at design.parts.2."""
    r = client.post(
        "/v1/evaluations", json={"design": {"parts": ["base-plate", "X5-4", "X5-9"]}, "task": ARC}
    )
    assert r.status_code == 422 and _fields(r) == ["design.parts.2"]


def test_a_cut_outside_its_range_in_an_evaluation_names_its_part(client: TestClient) -> None:
    """A link cut to 700 mm of one cut from 100 to 600 mm is a 422 at design.parts.2.part."""
    design = {"parts": ["base-plate", "X5-1", "link-cut-0@700mm", "X5-1", "welding-torch"]}
    r = client.post(
        "/v1/evaluations", json={"design": design, "task": ARC, "catalog": "hebi-x-cut"}
    )
    assert r.status_code == 422 and _fields(r) == ["design.parts.2.part"]
    assert "cut from 100 to 600 mm, not to 700 mm" in r.json()["errors"][0]["problem"]


def test_a_cut_link_is_a_part_of_its_catalog(client: TestClient) -> None:
    """GET a link cut to length gives its range; GET it cut to 333 mm gives that cut,
    its output 0.233 m further along x and its price 23.30 higher."""
    listed = client.get("/v1/catalogs/hebi-x-cut/parts/link-cut-0").json()
    assert listed["cut_to_length"] == {
        "extension_range_m": [0.1, 0.6],
        "price_per_m": 100.0,
        "mass_per_m": 0.4,
    }
    made = client.get("/v1/catalogs/hebi-x-cut/parts/link-cut-0@333mm").json()
    assert made["cut_to_m"] == 0.333 and made["cut_to_length"] is None
    gained = made["output"]["xyz_m"][0] - listed["output"]["xyz_m"][0]
    assert gained == pytest.approx(0.233)
    assert made["price"] - listed["price"] == pytest.approx(23.3)
    assert client.get("/v1/catalogs/hebi-x-cut/parts/link-cut-0@900mm").status_code == 404


def test_catalogs_and_parts_are_listed(client: TestClient) -> None:
    """The catalogs, one catalog's parts, one part; unknown ones are 404s."""
    assert [c["name"] for c in client.get("/v1/catalogs").json()] == [
        "hebi-x",
        "hebi-x-cut",
        "tiny",
    ]
    detail = client.get("/v1/catalogs/hebi-x").json()
    assert detail["part_count"] == len(detail["parts"]) == 37
    part = client.get("/v1/catalogs/hebi-x/parts/X8-16").json()
    assert part["actuator"]["peak_torque_nm"] == 44.0
    assert client.get("/v1/catalogs/nope").status_code == 404
    assert client.get("/v1/catalogs/hebi-x/parts/nope").status_code == 404


def test_the_task_schema_and_openapi_are_published(client: TestClient) -> None:
    """GET /v1/schemas/task is the task JSON Schema; /openapi.json lists the routes."""
    schema = client.get("/v1/schemas/task").json()
    assert set(schema["required"]) == {"end_effector", "trajectories"}
    paths = client.get("/openapi.json").json()["paths"]
    assert {
        "/v1/jobs",
        "/v1/jobs/{job_id}",
        "/v1/jobs/{job_id}/events",
        "/v1/jobs/{job_id}/cancel",
        "/v1/jobs/{job_id}/design",
        "/v1/jobs/{job_id}/package",
        "/v1/catalogs",
        "/v1/evaluations",
        "/v1/schemas/task",
    } <= set(paths)


def test_health_and_readiness(client: TestClient) -> None:
    """/healthz and /readyz answer 200 with a working database."""
    assert client.get("/healthz").json() == {"status": "ok"}
    assert client.get("/readyz").json() == {"status": "ready"}


def test_readiness_fails_without_the_database_file(client: TestClient, data_dir: Path) -> None:
    """The database file deleted under a running server: /readyz is a 503 saying so."""
    (data_dir / "armsynth.db").unlink()
    r = client.get("/readyz")
    assert (r.status_code, "database" in r.json()["detail"]) == (503, True)


def test_readiness_on_postgresql_is_a_503_while_the_jobs_table_is_locked(
    postgres: TempPostgres,
) -> None:
    """PostgreSQL: ready, then 503 with Retry-After within the half second while another
    session holds the jobs table, then ready again."""
    url = postgres.create_database("readiness")
    settings = Settings(data_dir="unused", database_url=url)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        before = c.get("/readyz").status_code
        with psycopg.connect(url.replace("+psycopg", "")) as other:
            other.execute("LOCK TABLE jobs IN ACCESS EXCLUSIVE MODE")
            locked = c.get("/readyz")
        after = c.get("/readyz").status_code
        c.app.state.engine.dispose()  # type: ignore[attr-defined]
    assert (before, locked.status_code, locked.headers["retry-after"], after) == (
        200,
        503,
        "5",
        200,
    )


def _server_processes(postgres: TempPostgres) -> list[int]:
    """The PostgreSQL server's processes: its postmaster and every backend."""
    postmaster = int((postgres.data / "postmaster.pid").read_text().split()[0])
    out = subprocess.run(["pgrep", "-P", str(postmaster)], capture_output=True, text=True)
    return [postmaster, *(int(p) for p in out.stdout.split())]


@pytest.mark.slow
@pytest.mark.serial
def test_readiness_answers_within_its_budget_while_postgresql_is_frozen(
    postgres: TempPostgres,
) -> None:
    """PostgreSQL stopped (SIGSTOP: its sockets still accept, nothing answers): /readyz
    is a 503 within its second, three times running (it took the database's whole
    freeze before), then ready again once the server goes on."""
    url = postgres.create_database("frozen")
    settings = Settings(data_dir="unused", database_url=url)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        before = c.get("/readyz").status_code
        processes = _server_processes(postgres)

        def resume() -> None:
            for pid in processes:
                os.kill(pid, signal.SIGCONT)

        for pid in processes:
            os.kill(pid, signal.SIGSTOP)
        thaw = threading.Timer(15, resume)  # a probe that waits for the database fails late
        thaw.start()
        try:
            started = time.monotonic()
            frozen = [c.get("/readyz") for _ in range(3)]
            took_s = time.monotonic() - started
        finally:
            thaw.cancel()
            resume()
        deadline = time.monotonic() + 30
        while (after := c.get("/readyz").status_code) != 200 and time.monotonic() < deadline:
            time.sleep(0.2)
        c.app.state.engine.dispose()  # type: ignore[attr-defined]
    assert (before, [r.status_code for r in frozen], after) == (200, [503] * 3, 200)
    assert took_s < 3 * 1.5 and all(r.headers["retry-after"] == "5" for r in frozen)


def test_a_session_postgresql_ended_idle_in_its_transaction_is_a_transient_error(
    postgres: TempPostgres,
) -> None:
    """The error a request meets when the server ended its session idle in a
    transaction (SQLSTATE 25P03) answers 503 with Retry-After, not 500."""
    url = postgres.create_database("idle")
    engine = create_engine(
        url, connect_args={"options": "-c idle_in_transaction_session_timeout=200ms"}
    )
    with pytest.raises(DBAPIError) as caught, engine.connect() as conn:
        conn.exec_driver_sql("BEGIN")
        conn.exec_driver_sql("SELECT 1")
        time.sleep(0.6)
        conn.exec_driver_sql("SELECT 1")
    engine.dispose()
    assert transient(caught.value)


def test_readiness_fails_below_the_free_disk_floor(tmp_path: Path) -> None:
    """With a floor above the disk's free space, /readyz is a 503 with Retry-After."""
    settings = Settings(data_dir=str(tmp_path / "data"), min_free_disk_bytes=2**62)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        r = c.get("/readyz")
    assert (r.status_code, r.headers["retry-after"]) == (503, "5")


def test_a_locked_database_is_a_503_with_retry_after(client: TestClient, data_dir: Path) -> None:
    """Another process holding the write lock: /readyz answers 503 at once, not 500."""
    import sqlite3

    other = sqlite3.connect(data_dir / "armsynth.db", isolation_level=None)
    other.execute("BEGIN EXCLUSIVE")
    try:
        r = client.get("/readyz")
    finally:
        other.execute("ROLLBACK")
        other.close()
    assert (r.status_code, r.headers["retry-after"]) == (503, "5")


@pytest.mark.slow
def test_a_submission_that_meets_a_locked_database_is_a_503(
    client: TestClient, data_dir: Path
) -> None:
    """POST /v1/jobs while another process holds the write lock past the busy timeout:
    503 with Retry-After (was a 500), and the job can be submitted once the lock goes."""
    import sqlite3

    other = sqlite3.connect(data_dir / "armsynth.db", isolation_level=None)
    other.execute("BEGIN EXCLUSIVE")
    try:
        r = client.post("/v1/jobs", json={"task": ARC})
    finally:
        other.execute("ROLLBACK")
        other.close()
    assert (r.status_code, r.headers["retry-after"]) == (503, "5")
    assert _submit(client).status_code == 202


def test_an_unknown_host_header_is_refused(client: TestClient) -> None:
    """Host: evil.example is a 400 problem; localhost is served."""
    refused = client.get("/healthz", headers={"Host": "evil.example:8000"})
    assert (refused.status_code, refused.headers["content-type"]) == (
        400,
        "application/problem+json",
    )
    assert client.get("/healthz").status_code == 200


@pytest.mark.parametrize("host", ["[::1]:8000", "[::1]", "127.0.0.1:8000", "LOCALHOST"])
def test_loopback_hosts_are_served_whatever_their_form(client: TestClient, host: str) -> None:
    assert client.get("/healthz", headers={"Host": host}).status_code == 200


def test_cors_is_off_unless_origins_are_listed(tmp_path: Path) -> None:
    """No ACAO header by default; with ARMSYNTH_CORS_ORIGINS set, that origin only."""
    headers = {"Origin": "https://dash.example", "Access-Control-Request-Method": "GET"}
    for origins, expected in (("", None), ("https://dash.example", "https://dash.example")):
        settings = Settings(data_dir=str(tmp_path / origins[:5]), cors_origins=origins)
        with TestClient(create_app(settings), base_url="http://localhost") as c:
            r = c.options("/v1/jobs", headers=headers)
        assert r.headers.get("access-control-allow-origin") == expected


def test_a_full_disk_is_a_503_with_retry_after(
    client: TestClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that meets ENOSPC answers 503 with Retry-After (was a 500)."""
    import errno

    from jobs.queue import Queue

    def full(*_: Any, **__: Any) -> Any:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Queue, "enqueue", full)
    r = client.post("/v1/jobs", json={"task": ARC})
    assert (r.status_code, r.headers["retry-after"]) == (503, "60")
    assert r.headers["content-type"] == "application/problem+json"


def test_a_job_asked_to_relax_lengths_says_so_in_its_result(
    client: TestClient, data_dir: Path
) -> None:
    """options.relax_lengths reaches the search: by default the result's acceptance
    settings say the lengths were relaxed; with false, each link was scored as it is."""
    relaxed = _submit(client).headers["location"]
    plain = _submit(client, relax_lengths=False).headers["location"]
    assert run_queued_jobs(data_dir) == 2
    assert client.get(relaxed).json()["result"]["acceptance"]["link_lengths"] == "relaxed"
    assert client.get(plain).json()["result"]["acceptance"]["link_lengths"] == "each"


def test_relax_lengths_must_be_a_boolean(client: TestClient) -> None:
    """A string for options.relax_lengths is a 422 naming the field."""
    r = client.post("/v1/jobs", json={"task": ARC, "options": {"relax_lengths": "yes"}})
    assert _fields(r) == ["options.relax_lengths"]


def test_head_answers_where_get_does_with_its_headers_and_no_body(client: TestClient) -> None:
    url = _submit(client).headers["location"]
    got, head = client.get(url), client.head(url)
    assert (head.status_code, head.content) == (200, b"")
    assert head.headers["etag"] == got.headers["etag"]
    assert head.headers["content-length"] == got.headers["content-length"]


def test_a_body_that_is_not_json_by_its_content_type_is_a_415(client: TestClient) -> None:
    r = client.post("/v1/jobs", content=b"task=1", headers={"Content-Type": "text/plain"})
    assert (r.status_code, r.headers["content-type"]) == (415, "application/problem+json")
    assert r.json()["detail"] == "Content-Type 'text/plain': the API takes application/json"


def test_an_empty_idempotency_key_is_a_422_naming_the_header(client: TestClient) -> None:
    task = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
    r = client.post("/v1/jobs", json={"task": task}, headers={"Idempotency-Key": " "})
    assert _fields(r) == ["Idempotency-Key"]


def test_every_answer_says_nosniff_errors_included(client: TestClient) -> None:
    answers = [client.get("/healthz"), client.get("/v1/jobs/nope"), client.get("/openapi.json")]
    assert [r.headers["x-content-type-options"] for r in answers] == ["nosniff"] * 3


def test_an_unforeseen_error_is_a_500_with_a_reference_found_in_the_log(
    data_dir: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """A bug in a route: the client gets a problem+json 500 naming an opaque reference,
    not the error; the server's log has the traceback under that reference."""
    app = create_app(Settings(data_dir=str(data_dir)))

    def broken() -> None:
        raise ZeroDivisionError("a secret detail")

    app.add_api_route("/v1/broken", broken)
    with TestClient(app, base_url="http://localhost", raise_server_exceptions=False) as c:
        r = c.get("/v1/broken")
    reference = r.json()["detail"].split("reference ")[1].split(" ")[0]
    logged = [rec for rec in caplog.records if getattr(rec, "reference", None) == reference]
    assert (r.status_code, r.headers["content-type"]) == (500, "application/problem+json")
    assert "secret" not in r.text and len(logged) == 1 and logged[0].exc_info is not None


def test_a_task_validates_as_a_job_would_and_nothing_is_queued(client: TestClient) -> None:
    """POST /v1/tasks/validate: 200 with the frame count for a body POST /v1/jobs takes,
    and no job is queued by it."""
    r = client.post("/v1/tasks/validate", json={"task": ARC, "options": {"time_limit": 20}})
    frames = sum(len(t["frames"]) for t in ARC["trajectories"])
    assert (r.status_code, r.json()) == (
        200,
        {
            "valid": True,
            "catalog": "hebi-x",
            "catalog_version": get_catalog("hebi-x").version,
            "trajectories": len(ARC["trajectories"]),
            "frames": frames,
        },
    )
    assert client.get("/v1/jobs").json()["items"] == []


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"options": {"time_limit": 10_000}}, "options.time_limit"),  # above the server's limit
        (
            {"task": {**ARC, "end_effector": "no-such-tool"}},
            "task.end_effector",
        ),  # not in the catalog
        ({"task": {**ARC, "clearance_m": -0.01}}, "task.clearance_m"),
        ({"catalog": "no-such-catalog"}, "catalog"),
    ],
)
def test_a_task_that_would_be_refused_is_a_422_naming_its_field(
    client: TestClient, change: dict[str, Any], field: str
) -> None:
    """The dry run refuses what the submission would, with the same problem."""
    body = {"task": ARC, "options": {"time_limit": 20}, **change}
    checked = client.post("/v1/tasks/validate", json=body)
    submitted = client.post("/v1/jobs", json=body)
    assert checked.status_code == submitted.status_code == 422
    assert _fields(checked) == _fields(submitted) == [field]
    assert checked.json()["errors"] == submitted.json()["errors"]
