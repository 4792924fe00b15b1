"""The budget contract through the service: a real server and a real worker process."""

from __future__ import annotations

import itertools
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Any

import pytest

from bench.unseen import enclosure_reach, far_seam
from tests.helpers import ROOT
from tests.test_e2e import Service, _call, _ended

pytestmark = [pytest.mark.slow, pytest.mark.serial]  # latency bounds: run alone


def _seconds(iso: str) -> float:
    return datetime.fromisoformat(iso.replace("Z", "+00:00")).timestamp()


def _ran_s(job: Any) -> float:
    """From the worker's claim to the job's end (s), as the service recorded them."""
    return _seconds(job["finished_at"]) - _seconds(job["started_at"])


def _watch(service: Service, job_id: str, timeout_s: float) -> tuple[Any, list[float]]:
    """Poll the job until it ends; the wall-clock times its progress changed."""
    changes: list[float] = []
    last = None
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        job = service.job(job_id)
        progress = job.get("progress")
        if job["status"] == "running" and progress != last:
            changes.append(time.time())
            last = progress
        if _ended(job):
            return job, changes
        time.sleep(0.1)
    raise AssertionError(f"job {job_id} did not end within {timeout_s} s")


def test_an_unreachable_job_ends_by_its_time_limit_with_progress_every_second(
    service: Service,
) -> None:
    """The seam 2.5 m away with a 10 s limit: failed, 'no design: the time limit ran out',
    within 11 s of its claim; progress changed at least every 2 s (the worker's 1 s
    heartbeat carries it) all the way."""
    service.start_workers(1)
    job_id = service.submit_task(far_seam(), time_limit=10)
    job, changes = _watch(service, job_id, 90)
    assert job["status"] == "failed"
    assert job["verdict"] == "no design: the time limit ran out"
    assert _ran_s(job) <= 11.0
    assert max(b - a for a, b in itertools.pairwise(changes)) <= 2.0


def test_a_cancel_three_seconds_into_a_long_job_ends_it_within_two(service: Service) -> None:
    service.start_workers(1)
    job_id = service.submit_task(far_seam(), time_limit=60)
    service.wait(job_id, lambda j: j["status"] == "running", timeout_s=60)
    started = _seconds(service.job(job_id)["started_at"])
    time.sleep(max(0.0, started + 3.0 - time.time()))
    _call(f"{service.url}/v1/jobs/{job_id}/cancel", "POST")
    cancelled_at = time.time()
    job = service.wait(job_id, _ended, timeout_s=30)
    assert job["status"] == "cancelled"
    assert _seconds(job["finished_at"]) - cancelled_at <= 2.0
    assert job["ended_by"] == "cancelled"


def test_a_job_the_limit_cuts_short_keeps_its_best_design_and_says_why(
    service: Service,
) -> None:
    """Reach goals inside a 30,000-triangle enclosure mesh, 10 s: a design and its
    package by 11 s, the verdict saying whether it is proven and why the search ended."""
    service.start_workers(1)
    job_id = service.submit_task(enclosure_reach(), time_limit=10)
    job = service.wait(job_id, _ended, timeout_s=90)
    assert job["status"] == "succeeded"
    assert _ran_s(job) <= 11.0
    if job["result"]["proven_optimal"]:
        assert job["verdict"] == "proven optimal: the proof closed"
    else:
        assert job["verdict"].startswith("not proven (gap ")
        assert job["verdict"].endswith(": the time limit ran out")
    status, package = _call(f"{service.url}/v1/jobs/{job_id}/package")
    assert status == 200 and package[:2] == b"PK"


def test_submit_wait_prints_the_verdict_and_saves_the_package_by_task_name(
    service: Service, tmp_path: Path
) -> None:
    service.start_workers(1)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "service.cli",
            "submit",
            str(ROOT / "examples" / "arc-1dof.json"),
            "--url",
            service.url,
            "--wait",
            "--out",
            str(tmp_path / "out"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    job_id = done.stdout.split()[1]
    assert done.returncode == 0, done.stderr
    assert "None" not in done.stdout
    assert "verdict  proven optimal: the proof closed" in done.stdout.splitlines()
    assert [p.name for p in (tmp_path / "out").iterdir()] == [f"arc-1dof-{job_id[:8]}.zip"]
    _, job = _call(f"{service.url}/v1/jobs/{job_id}")
    notes = [n["message"] for n in job["result"]["notes"]]
    printed = [
        line.removeprefix("note     ")
        for line in done.stdout.splitlines()
        if line.startswith("note     ")
    ]
    assert notes and printed == notes  # the design's notes, as the API has them
