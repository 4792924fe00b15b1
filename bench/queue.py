"""``python -m bench.queue``: the job queue on each backend, SQLite and PostgreSQL, side by
side in one run (PostgreSQL: the machine's own, in a temporary directory).

- **Latency**: a real server with one idle worker; a small job submitted over HTTP, and
  the time from its creation to its claim (the job's own ``created_at`` and
  ``started_at``), over several jobs one after another.
- **Queue throughput**: jobs per second through the queue alone (enqueue, claim,
  heartbeat, finish with a small package), four processes claiming at once, so the
  figure is the database's, not the search's.
- **End-to-end throughput**: tiny jobs (``arc-1dof``, about 0.3 s of search each) run by
  two worker processes, from the first submission to the last end.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import statistics
import subprocess
import tempfile
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from sqlalchemy.exc import OperationalError

from bench.postgres import TempPostgres
from bench.service import call as _call
from bench.service import start_server
from jobs.contract import JobStatus
from jobs.db import make_engine, sqlite_url
from jobs.queue import NewJob, Queue

ROOT = Path(__file__).resolve().parent.parent
ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())


def _serve(database_url: str, data: Path, workers: int) -> tuple[subprocess.Popen[bytes], str]:
    server, url = start_server(
        data, workers, database_url, {"ARMSYNTH_MAX_QUEUED_PER_TENANT": "100000"}
    )
    time.sleep(3)  # the workers import the engine and start listening
    return server, url


def _seconds(stamp: str) -> float:
    return datetime.fromisoformat(stamp).timestamp()


def _wait_ended(url: str, job_id: str) -> dict[str, Any]:
    while True:
        _, job = _call(f"{url}/v1/jobs/{job_id}")
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return dict(job)
        time.sleep(0.05)


def latency(url: str, runs: int) -> list[float]:
    """Creation to claim (ms) of ``runs`` small jobs, each submitted to an idle worker
    (after one job that the worker's start does not delay)."""
    _, warm = _call(f"{url}/v1/jobs", "POST", {"task": ARC})
    _wait_ended(url, warm["id"])
    waits = []
    for seed in range(runs):
        _, job = _call(f"{url}/v1/jobs", "POST", {"task": ARC, "options": {"seed": seed}})
        ended = _wait_ended(url, job["id"])
        waits.append(1e3 * (_seconds(ended["started_at"]) - _seconds(ended["created_at"])))
        time.sleep(0.3)  # the worker is idle again, waiting
    return waits


def end_to_end(url: str, jobs: int) -> float:
    """Jobs per second: ``jobs`` tiny jobs from the first submission to the last end."""
    started = time.perf_counter()
    ids = [
        _call(f"{url}/v1/jobs", "POST", {"task": ARC, "options": {"seed": s}})[1]["id"]
        for s in range(jobs)
    ]
    for job_id in ids:
        _wait_ended(url, job_id)
    return jobs / (time.perf_counter() - started)


def _drain(database_url: str, package: str, name: str) -> tuple[int, int]:
    """Claim, heartbeat and finish until the queue is empty; (jobs done, claims that met
    a busy database and were tried again, as a worker does)."""
    queue = Queue(make_engine(database_url))
    done = busy = 0
    while True:
        try:
            claimed = queue.claim(name)
        except OperationalError:
            busy += 1
            time.sleep(0.05)
            continue
        if claimed is None:
            break
        queue.heartbeat(claimed.id, name, {"expanded": 1})
        queue.finish(claimed.id, name, JobStatus.SUCCEEDED, package=Path(package))
        done += 1
    queue.engine.dispose()
    return done, busy


def queue_throughput(
    database_url: str, jobs: int, processes: int, package: Path
) -> tuple[float, int]:
    """Jobs per second through the queue alone: ``jobs`` enqueued, then drained by
    ``processes`` processes (claim, heartbeat, finish storing ``package``); and the
    claims that met a busy database."""
    queue = Queue(make_engine(database_url))
    for k in range(jobs):
        queue.enqueue(NewJob("tiny", "{}", "{}", f"j{k}", None, "h"))
    queue.engine.dispose()
    context = mp.get_context("spawn")
    with context.Pool(processes) as pool:
        started = time.perf_counter()
        done = pool.starmap(
            _drain, [(database_url, str(package), f"bench:{i}") for i in range(processes)]
        )
        elapsed = time.perf_counter() - started
    assert sum(d for d, _ in done) == jobs, done
    return jobs / elapsed, sum(b for _, b in done)


def claim_cost(database_url: str, queued: int = 3000, claims: int = 60) -> float:
    """The median time of one claim (ms) with ``queued`` jobs of 5 tenants waiting."""
    queue = Queue(make_engine(database_url))
    for k in range(queued):
        queue.enqueue(NewJob("tiny", "{}", "{}", f"c{k}", None, "h", tenant=f"t{k % 5}"))
    times = []
    for i in range(claims):
        started = time.perf_counter()
        queue.claim(f"cost:{i}")
        times.append(1e3 * (time.perf_counter() - started))
    queue.engine.dispose()
    return statistics.median(times)


def measure(name: str, database_url: str, data: Path, runs: int, package: Path) -> dict[str, Any]:
    drained = [queue_throughput(database_url, 500, 4, package) for _ in range(runs)]
    claim_ms = claim_cost(database_url)  # (after: its jobs are left queued, then purged)
    with make_engine(database_url).begin() as conn:
        conn.exec_driver_sql("DELETE FROM jobs WHERE status = 'queued'")
    server, url = _serve(database_url, data, workers=1)
    try:
        waits = latency(url, 5 * runs)
    finally:
        server.terminate()
        server.wait(timeout=60)
    server, url = _serve(database_url, data, workers=2)
    try:
        e2e = [end_to_end(url, 40) for _ in range(runs)]
    finally:
        server.terminate()
        server.wait(timeout=60)
    return {
        "backend": name,
        "latency_median_ms": statistics.median(waits),
        "latency_max_ms": max(waits),
        "queue_jobs_per_s": statistics.median(rate for rate, _ in drained),
        "busy_claims": sum(busy for _, busy in drained),
        "claim_ms": claim_ms,
        "end_to_end_jobs_per_s": statistics.median(e2e),
    }


def queue_benchmark(runs: int = 3) -> list[dict[str, Any]]:
    """Both backends, side by side (see the module)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp, TempPostgres() as pg:
        package = Path(tmp) / "package.zip"
        package.write_bytes(os.urandom(200_000))  # about the size of a small arm's zip
        rows.append(measure("SQLite", sqlite_url(Path(tmp) / "sqlite"), Path(tmp) / "s", runs,
                            package))  # fmt: skip
        rows.append(
            measure("PostgreSQL", pg.create_database("bench"), Path(tmp) / "p", runs, package)
        )
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| backend | creation to claim, idle worker (median / max) | queue alone, 4 "
        "processes | claims that met a busy database | one claim, 3000 queued | tiny jobs "
        "end to end, 2 workers |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['backend']} | {r['latency_median_ms']:.0f} / {r['latency_max_ms']:.0f} ms | "
            f"{r['queue_jobs_per_s']:.0f} jobs/s | {r['busy_claims']} | {r['claim_ms']:.1f} ms | "
            f"{r['end_to_end_jobs_per_s']:.1f} jobs/s |"
        )
    return "\n".join(lines)


def main() -> int:
    print(table(queue_benchmark()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
