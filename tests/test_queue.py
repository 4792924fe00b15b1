"""The queue's rules on real databases, each rule on SQLite and on PostgreSQL: claims,
leases, attempts, cancels, events, packages, wake-ups."""

from __future__ import annotations

import json
import random
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlmodel import Session, select

from jobs.db import Job, JobEvent, make_engine
from jobs.packages import CHUNK_BYTES, read_package
from jobs.queue import NewJob, Queue, new_job_id
from jobs.retention import purge_finished
from jobs.wakeup import Wakeups

LEASE_S = 15.0


class Clock:
    """A clock the test moves by hand (s)."""

    def __init__(self) -> None:
        self.now = 1_800_000_000.0

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def queue(database_url: str, clock: Clock) -> Iterator[Queue]:
    queue = Queue(make_engine(database_url), lease_s=LEASE_S, clock=clock)
    yield queue
    queue.engine.dispose()


def _add(queue: Queue, clock: Clock, max_attempts: int = 3, tenant: str = "default") -> str:
    clock.advance(0.001)  # jobs are made one after another
    now = clock()
    job = Job(
        id=new_job_id(),
        catalog="tiny",
        task_json=json.dumps({}),
        options_json="{}",
        created_at=now,
        updated_at=now,
        max_attempts=max_attempts,
        tenant=tenant,
    )
    with Session(queue.engine) as s:
        s.add(job)
        s.commit()
        return job.id


def _job(queue: Queue, job_id: str) -> Job:
    with Session(queue.engine) as s:
        job = s.get(Job, job_id)
        assert job is not None
        return job


def test_jobs_are_claimed_oldest_first_and_once(queue: Queue, clock: Clock) -> None:
    """Two jobs, three claims: the older one first, then the other, then nothing."""
    first, second = _add(queue, clock), _add(queue, clock)
    a, b = queue.claim("w1"), queue.claim("w2")
    assert a is not None and b is not None
    assert (a.id, b.id) == (first, second) and queue.claim("w3") is None


def test_a_lost_job_is_taken_up_then_failed_after_its_attempts(queue: Queue, clock: Clock) -> None:
    """A job whose workers keep dying runs 3 times, then fails saying why."""
    job_id = _add(queue, clock, max_attempts=3)
    for attempt in (1, 2, 3):
        claimed = queue.claim(f"w{attempt}")
        assert claimed is not None and claimed.attempt == attempt
        clock.advance(LEASE_S * 1.5)  # the worker dies: no heartbeat
    assert queue.claim("w4") is None
    job = _job(queue, job_id)
    assert job.status == "failed" and job.error == ("its worker was lost 3 times (attempt limit 3)")


def test_a_job_cancelled_while_its_worker_died_ends_cancelled(queue: Queue, clock: Clock) -> None:
    """Cancel asked, then the worker's lease runs out: cancelled, not run again."""
    job_id = _add(queue, clock)
    assert queue.claim("w1") is not None
    assert queue.cancel(job_id) == "requested"
    clock.advance(LEASE_S * 1.5)
    assert queue.claim("w2") is None and _job(queue, job_id).status == "cancelled"


def test_a_worker_that_lost_its_lease_writes_nothing(queue: Queue, clock: Clock) -> None:
    """After another worker took the job, the first one's heartbeat and result fail."""
    job_id = _add(queue, clock)
    assert queue.claim("w1") is not None
    clock.advance(LEASE_S * 1.5)
    assert queue.claim("w2") is not None
    assert queue.heartbeat(job_id, "w1", None) is None
    assert queue.finish(job_id, "w1", "succeeded") is False
    assert queue.finish(job_id, "w2", "succeeded") is True
    assert _job(queue, job_id).lease_owner is None


def test_a_heartbeat_keeps_the_lease_and_reports_cancel(queue: Queue, clock: Clock) -> None:
    """Heartbeats past the lease keep the job; a cancel request shows in the answer."""
    job_id = _add(queue, clock)
    assert queue.claim("w1") is not None
    for _ in range(3):
        clock.advance(LEASE_S * 0.5)
        assert queue.heartbeat(job_id, "w1", {"expanded": 1}) is False
    assert queue.claim("w2") is None
    queue.cancel(job_id)
    assert queue.heartbeat(job_id, "w1", None) is True


def test_a_handed_back_job_is_queued_with_its_attempts(queue: Queue, clock: Clock) -> None:
    """A warm stop gives the job back without counting the attempt."""
    job_id = _add(queue, clock)
    assert queue.claim("w1") is not None and queue.hand_back(job_id, "w1")
    job = _job(queue, job_id)
    assert (job.status, job.attempts, job.lease_owner) == ("queued", 0, None)


def _events(queue: Queue, job_id: str) -> list[tuple[str, str | None]]:
    with Session(queue.engine) as s:
        rows = s.exec(select(JobEvent).where(JobEvent.job_id == job_id).order_by(JobEvent.id))
        return [(e.action, e.worker) for e in rows]


def test_a_cancel_accepted_while_running_ends_cancelled_whatever_the_worker_found(
    queue: Queue, clock: Clock
) -> None:
    """Cancel answered 'requested', then the worker writes 'succeeded': the job is
    cancelled, and its one end event says so."""
    job_id = _add(queue, clock)
    assert queue.claim("w1") is not None and queue.cancel(job_id) == "requested"
    assert queue.finish(job_id, "w1", "succeeded") is True
    assert _job(queue, job_id).status == "cancelled"
    assert _events(queue, job_id) == [("claim", "w1"), ("cancelled", "w1")]


def test_a_cancelled_job_is_never_handed_back_to_the_queue(queue: Queue, clock: Clock) -> None:
    """A warm stop after an accepted cancel does not queue the job again."""
    job_id = _add(queue, clock)
    assert queue.claim("w1") is not None and queue.cancel(job_id) == "requested"
    assert queue.hand_back(job_id, "w1") is False
    assert queue.finish(job_id, "w1", "cancelled") is True
    assert (_job(queue, job_id).status, queue.claim("w2")) == ("cancelled", None)


def test_every_end_writes_one_event(queue: Queue, clock: Clock) -> None:
    """Cancelled while queued, cancelled while its worker was lost, failed after its
    attempts: each end has exactly one event, the reaper's where it ended the job."""
    queued, lost_cancelled, exhausted = (_add(queue, clock, max_attempts=1) for _ in range(3))
    assert queue.cancel(queued) == "cancelled"
    assert queue.claim("w1") is not None and queue.claim("w2") is not None
    assert queue.cancel(lost_cancelled) == "requested"
    clock.advance(LEASE_S * 1.5)
    assert queue.claim("w3") is None
    assert _events(queue, queued) == [("cancelled", None)]
    assert _events(queue, lost_cancelled) == [("claim", "w1"), ("cancelled", "reaper")]
    assert _events(queue, exhausted) == [("claim", "w2"), ("failed", "reaper")]


def test_the_log_line_carries_the_structured_fields() -> None:
    """A record with action, job and attempt prints them as key=value after the message."""
    import logging

    from worker.logs import FieldsFormatter

    record = logging.LogRecord(
        "worker", logging.INFO, __file__, 1, "job %s: %s", ("j1", "ok"), None
    )
    record.action, record.job, record.attempt = "job_end", "j1", 2
    line = FieldsFormatter().format(record)
    assert line.endswith("INFO worker: job j1: ok [action=job_end job=j1 attempt=2]")


def test_claims_take_tenants_in_turn(queue: Queue, clock: Clock) -> None:
    """Tenant a has 200 jobs queued before tenant b's one: a's oldest runs first, then
    b's, though 199 of a's are older."""
    a_jobs = [_add(queue, clock, tenant="a") for _ in range(200)]
    b_job = _add(queue, clock, tenant="b")
    first, second = queue.claim("w1"), queue.claim("w2")
    assert first is not None and second is not None
    assert (first.id, second.id) == (a_jobs[0], b_job)


def test_a_purge_deletes_jobs_ended_before_the_cut_and_their_events(
    queue: Queue, clock: Clock, tmp_path: Path
) -> None:
    """An old finished job goes with its events and package; a recent one and a queued one
    stay."""
    old, recent, waiting = (_add(queue, clock) for _ in range(3))
    assert queue.claim("w") is not None and queue.claim("w") is not None
    assert queue.finish(old, "w", "succeeded", package=_zip(tmp_path, 10))
    clock.advance(100)
    assert queue.finish(recent, "w", "failed")
    assert purge_finished(queue.engine, clock() - 50) == (1, [])
    assert queue.get(old) is None and queue.get(recent) is not None
    assert queue.get(waiting) is not None and _events(queue, old) == []
    assert list(read_package(queue.engine, old)) == []


def _zip(tmp_path: Path, size: int) -> Path:
    path = tmp_path / f"package-{size}.zip"
    path.write_bytes(random.Random(size).randbytes(size))
    return path


def test_a_success_stores_its_package_in_chunks_that_read_back_whole(
    queue: Queue, clock: Clock, tmp_path: Path
) -> None:
    """A package of 2.5 chunks comes back byte for byte, in 3 chunks, with its size."""
    job_id = _add(queue, clock)
    package = _zip(tmp_path, CHUNK_BYTES * 5 // 2)
    assert queue.claim("w1") is not None
    assert queue.finish(job_id, "w1", "succeeded", package=package)
    chunks = list(read_package(queue.engine, job_id))
    assert [len(c) for c in chunks] == [CHUNK_BYTES, CHUNK_BYTES, CHUNK_BYTES // 2]
    assert b"".join(chunks) == package.read_bytes()
    assert _job(queue, job_id).package_bytes == package.stat().st_size


def test_a_package_is_stored_only_by_a_success_that_holds_its_lease(
    queue: Queue, clock: Clock, tmp_path: Path
) -> None:
    """The worker that lost its lease and the one whose job was cancelled store none."""
    lost, cancelled = _add(queue, clock), _add(queue, clock)
    package = _zip(tmp_path, 100)
    assert queue.claim("w1") is not None and queue.claim("w2") is not None
    assert queue.cancel(cancelled) == "requested"
    assert queue.finish(cancelled, "w2", "succeeded", package=package)
    clock.advance(LEASE_S * 1.5)
    assert queue.claim("w3") is not None  # takes `lost` over
    assert queue.finish(lost, "w1", "succeeded", package=package) is False
    for job_id in (lost, cancelled):
        assert list(read_package(queue.engine, job_id)) == []
        assert _job(queue, job_id).package_bytes is None


def test_concurrent_claims_take_each_job_exactly_once(queue: Queue, clock: Clock) -> None:
    """Eight threads claim 40 jobs at once: every job is claimed by one of them, once."""
    jobs = {_add(queue, clock) for _ in range(40)}
    claimed: list[str] = []

    def claimer(name: str) -> None:
        while (c := queue.claim(name)) is not None:
            claimed.append(c.id)

    threads = [threading.Thread(target=claimer, args=(f"w{i}",)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(claimed) == sorted(jobs)


@pytest.mark.serial
def test_an_idle_worker_is_woken_by_a_new_job_on_postgresql_and_polls_on_sqlite(
    database_url: str,
) -> None:
    """On PostgreSQL a waiting worker returns when a job is queued, long before its poll
    (5 s); on SQLite it sleeps its poll (0.2 s)."""
    queue = Queue(make_engine(database_url))
    wakeups = Wakeups(queue.engine, poll_s=0.2, listen_poll_s=5.0)
    wakeups.listen()
    stop = threading.Event()
    submitter = threading.Timer(0.3, lambda: queue.enqueue(_new_job()))
    submitter.start()
    started = time.monotonic()
    wakeups.wait(stop)
    waited = time.monotonic() - started
    submitter.join()
    wakeups.close()
    queue.engine.dispose()
    if queue.backend == "postgresql":
        assert 0.3 <= waited < 2.0
    else:
        assert 0.2 <= waited < 0.3


def _new_job() -> NewJob:
    return NewJob("tiny", "{}", "{}", "t", None, "h")


def test_the_job_list_does_not_read_tasks_or_designs(database_url: str) -> None:
    """A page of jobs leaves their task and design unloaded (a task's meshes run to
    megabytes); what the list shows is loaded."""
    queue = Queue(make_engine(database_url))
    queue.enqueue(_new_job())
    (job,) = queue.page(None, 10).jobs
    queue.engine.dispose()
    assert {"task_json", "design_json"}.isdisjoint(job.__dict__)
    assert {"id", "status", "task_name", "options_json", "result_json"} <= set(job.__dict__)
