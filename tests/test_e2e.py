"""End to end: a real uvicorn server on a loopback port and real worker processes."""

from __future__ import annotations

import io
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
import urllib.error
import urllib.request
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yourdfpy
from sqlalchemy import create_engine, text

from core.model.targets import resolve_task
from core.model.task import parse_task
from jobs.db import sqlite_url
from tests.helpers import ROOT

pytestmark = pytest.mark.slow
LEASE_S = "3"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _call(url: str, method: str = "GET", body: Any = None) -> tuple[int, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        url, data=data, method=method, headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            raw = r.read()
            kind = r.headers.get("content-type", "")
            return r.status, json.loads(raw) if "json" in kind else raw
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read() or b"null")


class Service:
    """A server process and the worker processes started against its database (SQLite in
    its data directory, or the one ``database_url`` names)."""

    def __init__(
        self, data_dir: Path, database_url: str | None = None, env: dict[str, str] | None = None
    ) -> None:
        self.data_dir = data_dir
        self.database_url = database_url or sqlite_url(data_dir)
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.env = {
            **os.environ,
            "ARMSYNTH_LEASE_S": LEASE_S,
            "PYTHONUNBUFFERED": "1",
            # the tests send bursts on purpose; the request rate is tested on its own
            "ARMSYNTH_RATE_PER_S": "100000",
            "ARMSYNTH_RATE_BURST": "100000",
            "ARMSYNTH_FAILED_AUTH_PER_S": "100000",
            "ARMSYNTH_FAILED_AUTH_BURST": "100000",
            **(env or {}),
        }
        self.server = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "service.cli",
                "serve",
                "--port",
                str(self.port),
                "--workers",
                "0",
                "--data-dir",
                str(data_dir),
                "--database-url",
                self.database_url,
            ],
            cwd=ROOT,
            env=self.env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self.workers: list[subprocess.Popen[bytes]] = []
        deadline = time.time() + 60
        while time.time() < deadline:
            try:
                if _call(f"{self.url}/healthz")[0] == 200:
                    return
            except (urllib.error.URLError, ConnectionError):
                time.sleep(0.05)
        raise RuntimeError("the server did not start")

    def start_workers(self, concurrency: int) -> subprocess.Popen[bytes]:
        p = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "service.cli",
                "worker",
                "--concurrency",
                str(concurrency),
                "--database-url",
                self.database_url,
                "--lease",
                LEASE_S,
            ],
            cwd=ROOT,
            env=self.env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self.workers.append(p)
        return p

    def submit(self, example: str, **options: Any) -> str:
        task = json.loads((ROOT / "examples" / f"{example}.json").read_text())
        return self.submit_task(task, **options)

    def submit_task(self, task: dict[str, Any], **options: Any) -> str:
        status, job = _call(f"{self.url}/v1/jobs", "POST", {"task": task, "options": options})
        assert status == 202, job
        return str(job["id"])

    def job(self, job_id: str) -> Any:
        return _call(f"{self.url}/v1/jobs/{job_id}")[1]

    def wait(self, job_id: str, until: Callable[[Any], bool], timeout_s: float = 120) -> Any:
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            job = self.job(job_id)
            if until(job):
                return job
            time.sleep(0.05)
        raise AssertionError(f"job {job_id} stuck at {self.job(job_id)['status']}")

    def events(self) -> list[tuple[str, str, str]]:
        engine = create_engine(self.database_url)
        with engine.connect() as conn:
            rows = conn.execute(text("SELECT job_id, action, worker FROM job_events ORDER BY id"))
            events = [(a, b, c) for a, b, c in rows]
        engine.dispose()
        return events

    def stop(self) -> None:
        for p in [*self.workers, self.server]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in [*self.workers, self.server]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def _ended(job: Any) -> bool:
    return job["status"] in ("succeeded", "failed", "cancelled")


def test_a_job_runs_to_a_package_that_does_the_task(service: Service, tmp_path: Path) -> None:
    """Submit the weld seam, poll to succeeded, unzip: the URDF follows the task's frames;
    the job's result carries the timed motion (the 12 s seam, every joint in its limits)."""
    service.start_workers(1)
    job_id = service.submit("weld-seam", time_limit=60)
    job = service.wait(job_id, _ended)
    assert job["status"] == "succeeded", job
    motion = job["result"]["motion"]
    assert motion["cycle_time_s"] == 12.0 and motion["simulation"]["within_tolerance"]
    assert all(j["within_envelope"] and j["within_rating"] for j in motion["joints"])
    status, raw = _call(f"{service.url}/v1/jobs/{job_id}/package")
    assert status == 200
    zipfile.ZipFile(io.BytesIO(raw)).extractall(tmp_path / "unzipped")
    root = tmp_path / "unzipped" / "weld_seam_arm"
    robot = yourdfpy.URDF.load(str(root / "urdf" / "weld_seam_arm.urdf"))
    import pinocchio as pin

    assert pin.buildModelFromUrdf(str(root / "urdf" / "weld_seam_arm.urdf")).nq == len(
        robot.actuated_joint_names
    )
    task = parse_task(json.loads((ROOT / "examples" / "weld-seam.json").read_text()))
    targets = resolve_task(task)[0].tool_in_world
    lines = (root / "trajectory.csv").read_text().splitlines()[1:]
    assert len(lines) == len(targets)
    for line, target in zip(lines, targets, strict=True):
        robot.update_cfg(np.array([float(v) for v in line.split(",")[3:]]))
        tool = robot.get_transform("tcp", "world")
        assert np.linalg.norm(tool[:3, 3] - target[:3, 3]) <= task.tolerance.position
        assert np.arccos(np.clip(tool[:3, 2] @ target[:3, 2], -1, 1)) <= task.tolerance.orientation


@pytest.mark.serial
def test_a_cancelled_running_job_ends_cancelled_and_the_worker_goes_on(service: Service) -> None:
    """Cancel a long running job: cancelled within 3 s; the same worker runs the next job."""
    service.start_workers(1)
    long = service.submit("pick-place", time_limit=60)
    service.wait(long, lambda j: j["status"] == "running")
    _call(f"{service.url}/v1/jobs/{long}/cancel", "POST")
    cancelled_at = time.time()
    assert service.wait(long, _ended, timeout_s=10)["status"] == "cancelled"
    assert time.time() - cancelled_at < 3.0
    short = service.submit("arc-1dof", time_limit=20)
    assert service.wait(short, _ended)["status"] == "succeeded"
    workers = {w for job, action, w in service.events() if action == "claim"}
    assert len(workers) == 1


def test_a_killed_worker_s_job_is_finished_by_another_exactly_once(service: Service) -> None:
    """kill -9 the worker holding a job: the other worker takes it up; one result recorded."""
    service.start_workers(1)
    service.start_workers(1)
    job_id = service.submit("window-seal", time_limit=6)
    service.wait(job_id, lambda j: j["status"] == "running")
    time.sleep(0.5)
    with sqlite3.connect(service.data_dir / "armsynth.db") as db:
        (owner,) = db.execute("SELECT lease_owner FROM jobs WHERE id = ?", (job_id,)).fetchone()
    os.kill(int(owner.split(":")[1]), signal.SIGKILL)
    job = service.wait(job_id, _ended, timeout_s=60)
    assert job["status"] == "succeeded" and job["attempts"] == 2
    events = [(a, w) for j, a, w in service.events() if j == job_id]
    claims = [w for a, w in events if a == "claim"]
    assert len(claims) == 2 and claims[0] != claims[1]
    assert [a for a, _ in events if a != "claim"] == ["succeeded"]


def test_many_short_jobs_on_several_workers_each_run_once(service: Service) -> None:
    """12 jobs on 3 workers: all succeed, each recorded exactly once."""
    service.start_workers(3)
    ids = [service.submit("arc-1dof", time_limit=20, seed=i) for i in range(12)]
    for job_id in ids:
        assert service.wait(job_id, _ended)["status"] == "succeeded"
    ends = [j for j, action, _ in service.events() if action != "claim"]
    assert sorted(ends) == sorted(ids)


def test_a_fuzz_run_finds_no_server_error_and_every_answer_as_documented(
    service: Service,
) -> None:
    """schemathesis, bounded in examples, with a tenant's key: no 5xx from any operation,
    and every status code, content type and body as the OpenAPI documents them."""
    from jobs.db import make_engine
    from jobs.queue import Queue

    key = Queue(make_engine(sqlite_url(service.data_dir))).keys.create("fuzz")
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "schemathesis.cli",
            "run",
            f"{service.url}/openapi.json",
            "--checks",
            ",".join(
                [
                    "not_a_server_error",
                    "status_code_conformance",
                    "content_type_conformance",
                    "response_schema_conformance",
                ]
            ),
            "--max-examples",
            "25",
            "--exclude-path-regex",
            "/events$",
            "--request-timeout",
            "20",
            "--generation-deterministic",
            "-H",
            f"Authorization: Bearer {key}",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-3000:]


@pytest.mark.serial
def test_the_first_sigterm_hands_the_job_back_the_second_stops_at_once(service: Service) -> None:
    """SIGTERM to a busy worker: its job is queued again and it exits; twice: it exits now."""
    warm = service.start_workers(1)
    job_id = service.submit("pick-place", time_limit=60)
    service.wait(job_id, lambda j: j["status"] == "running")
    warm.send_signal(signal.SIGTERM)
    assert warm.wait(timeout=15) == 0
    assert service.job(job_id)["status"] == "queued"
    assert [a for j, a, _ in service.events() if j == job_id] == ["claim", "hand_back"]
    cold = service.start_workers(1)
    service.wait(job_id, lambda j: j["status"] == "running")
    cold.send_signal(signal.SIGTERM)
    cold.send_signal(signal.SIGTERM)
    started = time.time()
    cold.wait(timeout=15)
    assert time.time() - started < 5
