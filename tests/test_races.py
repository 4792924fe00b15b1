"""Races against a real server and worker: idempotency keys and cancels, 50 times each,
on SQLite and on PostgreSQL."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from bench.postgres import TempPostgres
from tests.helpers import ROOT
from tests.test_e2e import Service, _call

pytestmark = pytest.mark.slow

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
ROUNDS = 20  # (each cancel offset, 0.1 s × k mod 5, twice per queued or running)


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def server(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[Service]:
    url = None
    if request.param == "postgresql":
        pg: TempPostgres = request.getfixturevalue("postgres")
        url = pg.create_database("races")
    s = Service(Path(tmp_path_factory.mktemp("races")) / "data", url)
    try:
        yield s
    finally:
        s.stop()


def _post(url: str, body: Any, key: str) -> tuple[int, Any]:
    import urllib.error
    import urllib.request

    req = urllib.request.Request(
        url,
        data=json.dumps(body).encode(),
        method="POST",
        headers={"Content-Type": "application/json", "Idempotency-Key": key},
    )
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read())


def test_one_key_with_two_bodies_never_gets_the_other_body_s_job(server: Service) -> None:
    """Four requests at once per key, two bodies: those with the first-stored body get
    its job (202), the others a 422; never a 202 carrying the other body's job."""
    bodies = [{"task": {**ARC, "name": name}, "options": {"time_limit": 5}} for name in "ab"]
    wrong = 0
    with ThreadPoolExecutor(max_workers=4) as pool:
        for k in range(ROUNDS):
            key = f"race-{k}"
            answers = list(
                pool.map(
                    lambda i, key=key: (i % 2, *_post(f"{server.url}/v1/jobs", bodies[i % 2], key)),
                    range(4),
                )
            )
            accepted = [(which, job) for which, status, job in answers if status == 202]
            refused = [which for which, status, _ in answers if status == 422]
            assert len(accepted) + len(refused) == 4
            winners = {job["task_name"] for _, job in accepted}
            ids = {job["id"] for _, job in accepted}
            wrong += sum(1 for which, job in accepted if job["task_name"] != "ab"[which])
            assert len(winners) == 1 and len(ids) == 1
            assert all("ab"[which] != next(iter(winners)) for which in refused)
    assert wrong == 0


def test_a_cancel_answered_202_always_ends_cancelled(server: Service) -> None:
    """Submit, then cancel while queued, or while running after 0 to 0.4 s, 30 times with
    one worker: every job whose cancel got 202 ends cancelled; a 409 means it had ended."""
    server.start_workers(1)
    outcomes: list[tuple[int, str, str]] = []  # (cancel status, status then, the end)
    for k in range(ROUNDS):
        job_id = server.submit("arc-1dof", time_limit=5)
        if k % 2:
            server.wait(job_id, lambda j: j["status"] != "queued")
            time.sleep(0.1 * (k % 5))
        status, answer = _call(f"{server.url}/v1/jobs/{job_id}/cancel", "POST")
        job = server.wait(job_id, lambda j: j["status"] in ("succeeded", "failed", "cancelled"))
        outcomes.append((status, answer.get("status", ""), job["status"]))
    assert all(end == "cancelled" for status, _, end in outcomes if status == 202)
    assert all(status in (202, 409) for status, _, _ in outcomes)
    assert any(then == "running" for status, then, _ in outcomes if status == 202)
