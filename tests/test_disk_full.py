"""A full disk is waited out: a job that meets one goes back to the queue, its attempt
not counted, and runs to its end once there is room (a real search and package, the
package written on a 2 MB tmpfs that is filled and then emptied)."""

from __future__ import annotations

import json
import subprocess
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from jobs.db import make_engine, sqlite_url
from jobs.queue import NewJob, Queue
from tests.helpers import ROOT
from worker.runner import DISK_FULL_OUTCOME, run_job

pytestmark = pytest.mark.slow  # mounts a file system


@pytest.fixture
def small_disk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A 2 MB tmpfs, made the temporary directory the worker writes packages in."""
    mount = tmp_path / "small"
    mount.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mount)], check=True)
    monkeypatch.setattr(tempfile, "tempdir", str(mount))
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=True)


def _fill(directory: Path) -> Path:
    filler = directory / "filler"
    with open(filler, "wb") as f:
        try:
            while True:
                f.write(b"\0" * 65536)
                f.flush()
        except OSError:
            pass
    return filler


def test_a_job_that_meets_a_full_disk_is_handed_back_and_runs_once_there_is_room(
    tmp_path: Path, small_disk: Path
) -> None:
    queue = Queue(make_engine(sqlite_url(tmp_path / "data")))
    raw = (ROOT / "examples" / "arc-1dof.json").read_text()
    job, _ = queue.enqueue(NewJob("hebi-x", raw, "{}", json.loads(raw)["name"], None, "t"))
    filler = _fill(small_disk)
    first = queue.claim("w")
    assert first is not None
    full = run_job(first, queue, "w", threading.Event())
    waiting = queue.get(job.id)
    filler.unlink()
    second = queue.claim("w")
    assert second is not None
    roomy = run_job(second, queue, "w", threading.Event())
    ended = queue.get(job.id)
    assert (full, waiting.status, waiting.attempts) == (DISK_FULL_OUTCOME, "queued", 0)
    assert (roomy, ended.status, ended.attempts, ended.error) == ("succeeded", "succeeded", 1, None)
