"""API keys and tenants: the authorization matrix of every job and evaluation route."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from jobs.db import make_engine, sqlite_url
from jobs.queue import Queue
from service.app import create_app
from service.settings import Settings
from tests.helpers import ROOT, armsynth, run_queued_jobs

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
KIT = json.loads((ROOT / "parts_catalog" / "hebi-x" / "kits" / "A-2085-03.json").read_text())


@pytest.fixture
def data_dir(tmp_path: Path) -> Path:
    return tmp_path / "data"


@pytest.fixture
def client(data_dir: Path) -> Iterator[TestClient]:
    with TestClient(create_app(Settings(data_dir=str(data_dir))), base_url="http://localhost") as c:
        yield c


def _keys(data_dir: Path) -> dict[str, str]:
    queue = Queue(make_engine(sqlite_url(data_dir)))
    return {
        "alice": queue.keys.create("alice"),
        "bob": queue.keys.create("bob"),
        "admin": queue.keys.create("ops", admin=True),
    }


def _as(key: str | None) -> dict[str, str]:
    return {} if key is None else {"Authorization": f"Bearer {key}"}


def test_without_keys_the_server_is_open(client: TestClient) -> None:
    """No key in the database: a job is submitted and read with no Authorization."""
    r = client.post("/v1/jobs", json={"task": ARC})
    assert r.status_code == 202 and client.get(r.headers["location"]).status_code == 200


@pytest.mark.slow
def test_the_authorization_matrix(client: TestClient, data_dir: Path) -> None:
    """Each job route × no key, a wrong key, another tenant, the owner, an admin."""
    keys = _keys(data_dir)
    job = client.post("/v1/jobs", json={"task": ARC}, headers=_as(keys["alice"])).json()
    assert run_queued_jobs(data_dir) == 1
    url = f"/v1/jobs/{job['id']}"
    routes: list[tuple[str, str, Any]] = [
        ("GET", url, None),
        ("GET", f"{url}/design", None),
        ("GET", f"{url}/package", None),
        ("GET", f"{url}/events", None),
        ("POST", f"{url}/cancel", None),
    ]
    expected = {  # (no key, bad key, bob, alice, admin)
        "GET": (401, 401, 404, 200, 200),
        "POST": (401, 401, 404, 409, 409),  # the job has ended: a cancel is a 409
    }
    for method, path, body in routes:
        got = tuple(
            client.request(method, path, json=body, headers=_as(key)).status_code
            for key in (None, "ak_wrong", keys["bob"], keys["alice"], keys["admin"])
        )
        assert got == expected[method], (method, path, got)
    listed = {
        who: [j["id"] for j in client.get("/v1/jobs", headers=_as(keys[who])).json()["items"]]
        for who in ("alice", "bob", "admin")
    }
    assert listed == {"alice": [job["id"]], "bob": [], "admin": [job["id"]]}
    assert client.get("/v1/jobs").status_code == 401
    evaluation = {"design": {"parts": KIT["parts"]}, "task": ARC}
    assert client.post("/v1/evaluations", json=evaluation).status_code == 401
    assert (
        client.post("/v1/evaluations", json=evaluation, headers=_as(keys["bob"])).status_code == 200
    )


def test_a_401_is_a_problem_with_a_bearer_challenge(client: TestClient, data_dir: Path) -> None:
    """Without a key once keys exist: 401 problem+json with WWW-Authenticate: Bearer."""
    _keys(data_dir)
    r = client.get("/v1/jobs")
    assert r.status_code == 401
    assert r.headers["content-type"] == "application/problem+json"
    assert r.headers["www-authenticate"].startswith("Bearer")


def test_an_idempotency_key_is_per_tenant(client: TestClient, data_dir: Path) -> None:
    """Bob reusing Alice's Idempotency-Key gets a job of his own (not hers, and not a
    conflict that would tell him the key is taken); Alice's retry gets hers."""
    keys = _keys(data_dir)
    alice = client.post(
        "/v1/jobs", json={"task": ARC}, headers={**_as(keys["alice"]), "Idempotency-Key": "k"}
    )
    bob = client.post(
        "/v1/jobs", json={"task": ARC}, headers={**_as(keys["bob"]), "Idempotency-Key": "k"}
    )
    again = client.post(
        "/v1/jobs", json={"task": ARC}, headers={**_as(keys["alice"]), "Idempotency-Key": "k"}
    )
    assert [r.status_code for r in (alice, bob, again)] == [202, 202, 202]
    assert again.json()["id"] == alice.json()["id"] != bob.json()["id"]


@pytest.mark.slow
def test_keys_are_printed_once_and_stored_as_hashes(data_dir: Path) -> None:
    """armsynth keys create prints a key that works; the database holds only its hash."""
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "service.cli",
            "keys",
            "create",
            "--tenant",
            "t1",
            "--data-dir",
            str(data_dir),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    key = r.stdout.strip()
    assert r.returncode == 0 and key.startswith("ak_")
    assert Queue(make_engine(sqlite_url(data_dir))).keys.principal(key) == ("t1", False)
    assert key.encode() not in (data_dir / "armsynth.db").read_bytes()


@pytest.mark.slow
def test_serve_beyond_loopback_without_keys_refuses_to_start(data_dir: Path) -> None:
    """--host 0.0.0.0 with no keys: exit 2 naming the way out (keys or --insecure)."""
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "service.cli",
            "serve",
            "--host",
            "0.0.0.0",
            "--data-dir",
            str(data_dir),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "--insecure" in r.stderr and "keys create" in r.stderr


def test_a_tenant_past_its_queued_quota_gets_429_and_others_do_not(tmp_path: Path) -> None:
    """With 3 queued jobs allowed per tenant: Alice's 4th is a 429 with Retry-After; Bob
    still submits."""
    data_dir = tmp_path / "data"
    settings = Settings(data_dir=str(data_dir), max_queued_per_tenant=3)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        keys = _keys(data_dir)
        answers = [
            c.post("/v1/jobs", json={"task": ARC}, headers=_as(keys["alice"])) for _ in range(4)
        ]
        bob = c.post("/v1/jobs", json={"task": ARC}, headers=_as(keys["bob"]))
    assert [r.status_code for r in answers] == [202, 202, 202, 429]
    assert answers[3].headers["retry-after"] == "30" and bob.status_code == 202


def test_a_tenant_over_its_request_rate_gets_429_and_another_does_not(tmp_path: Path) -> None:
    """A burst of 2 at 1 request/s: Alice's third request at once is a 429 with
    Retry-After; Bob's first passes."""
    data_dir = tmp_path / "data"
    settings = Settings(data_dir=str(data_dir), rate_per_s=1.0, rate_burst=2.0)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        keys = _keys(data_dir)
        alice = [c.get("/v1/jobs", headers=_as(keys["alice"])).status_code for _ in range(3)]
        bob = c.get("/v1/jobs", headers=_as(keys["bob"]))
        third = c.get("/v1/jobs", headers=_as(keys["alice"]))
    assert alice == [200, 200, 429] and bob.status_code == 200
    assert int(third.headers["retry-after"]) >= 1


def test_a_revoked_key_gets_401_and_the_others_still_work(
    client: TestClient, data_dir: Path
) -> None:
    keys = _keys(data_dir)
    store = Queue(make_engine(sqlite_url(data_dir))).keys
    (alice,) = [k.id for k in store.list() if k.tenant == "alice"]
    assert store.revoke(alice) is not None
    statuses = [client.get("/v1/jobs", headers=_as(keys[who])).status_code for who in keys]
    assert statuses == [401, 200, 200]


def test_beyond_loopback_the_last_key_revoked_closes_the_server(
    client: TestClient, data_dir: Path
) -> None:
    """A server answering beyond loopback whose keys are all revoked while it runs: every
    request without a key is a 503 naming the way out (it was anonymous admin), and
    /readyz says not ready."""
    client.app.state.open_without_keys = False  # type: ignore[attr-defined]
    keys = _keys(data_dir)
    store = Queue(make_engine(sqlite_url(data_dir))).keys
    for info in store.list():
        store.revoke(info.id)
    answers = [client.get("/v1/jobs"), client.post("/v1/jobs", json={"task": ARC})]
    ready = client.get("/readyz")
    assert [r.status_code for r in answers] == [503, 503]
    assert "keys create" in answers[0].json()["detail"] and ready.status_code == 503
    assert client.get("/v1/jobs", headers=_as(keys["admin"])).status_code == 401


@pytest.mark.slow
def test_keys_list_shows_ids_and_tenants_and_revoke_deletes_one(data_dir: Path) -> None:
    created = [armsynth("keys", "create", "--tenant", t, "--data-dir", str(data_dir)) for t in "ab"]
    listed = armsynth("keys", "list", "--data-dir", str(data_dir))
    rows = [line.split() for line in listed.stdout.splitlines()]
    revoked = armsynth("keys", "revoke", rows[0][0], "--data-dir", str(data_dir))
    again = armsynth("keys", "list", "--data-dir", str(data_dir))
    unknown = armsynth("keys", "revoke", "no-such-id", "--data-dir", str(data_dir))
    assert [r.returncode for r in created] == [0, 0]
    assert [(r[1], r[2]) for r in rows] == [("a", "tenant"), ("b", "tenant")]
    assert all(c.stdout.strip() not in listed.stdout for c in created)
    assert revoked.returncode == 0 and [line.split()[1] for line in again.stdout.splitlines()] == [
        "b"
    ]
    assert unknown.returncode == 2 and "no-such-id" in unknown.stderr


@pytest.mark.slow
def test_a_server_on_all_interfaces_stays_closed_when_its_keys_are_deleted(
    data_dir: Path,
) -> None:
    """serve --host 0.0.0.0 with one key; the key's row deleted while it runs: a request
    without a key (sent over loopback) is a 503, not the open tenant's 200."""
    key = armsynth("keys", "create", "--tenant", "t", "--data-dir", str(data_dir)).stdout.strip()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    serve = subprocess.Popen(
        [sys.executable, "-m", "service.cli", "serve", "--host", "0.0.0.0", "--port",
         str(port), "--workers", "0", "--data-dir", str(data_dir)],
        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip

    def status(headers: dict[str, str]) -> int:
        request = urllib.request.Request(f"http://127.0.0.1:{port}/v1/jobs", headers=headers)
        try:
            with urllib.request.urlopen(request, timeout=10) as r:
                return int(r.status)
        except urllib.error.HTTPError as err:
            return err.code

    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                before = status(_as(key))
                break
            except (urllib.error.URLError, ConnectionError):
                assert time.monotonic() < deadline, "the server did not start"
                time.sleep(0.05)
        with make_engine(sqlite_url(data_dir)).begin() as conn:
            conn.exec_driver_sql("DELETE FROM api_keys")
        after = status({})
    finally:
        serve.terminate()
        serve.wait(timeout=30)
    assert (before, after) == (200, 503)


def test_a_post_without_a_key_is_refused_before_its_body_is_read(
    client: TestClient, data_dir: Path
) -> None:
    """With keys: a job body that is not even JSON, sent without a key, is a 401 (its
    body unread), not the 422 its parsing would give; with a key, the 422."""
    keys = _keys(data_dir)
    headers = {"Content-Type": "application/json"}
    anonymous = client.post("/v1/jobs", content=b"{not json", headers=headers)
    keyed = client.post("/v1/jobs", content=b"{not json", headers={**headers, **_as(keys["bob"])})
    assert (anonymous.status_code, keyed.status_code) == (401, 422)


def test_an_address_past_its_failed_authentications_gets_429_even_with_a_key(
    data_dir: Path,
) -> None:
    """Three failures allowed (then one a second): the fourth request without a valid
    key is a 429 with Retry-After, and so is the address's next, valid, one."""
    settings = Settings(data_dir=str(data_dir), failed_auth_burst=3, failed_auth_per_s=0.01)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        keys = _keys(data_dir)
        wrong = [c.get("/v1/jobs", headers=_as("ak_wrong")) for _ in range(4)]
        valid = c.get("/v1/jobs", headers=_as(keys["alice"]))
    assert [r.status_code for r in wrong] == [401, 401, 401, 429]
    assert valid.status_code == 429 and int(valid.headers["retry-after"]) >= 1
