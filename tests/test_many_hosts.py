"""Many hosts on one machine: PostgreSQL, the API and two worker hosts, each in a network
namespace of its own, joined by a bridge (in a namespace too). One worker host dies in
the middle (its processes killed with SIGKILL, its link taken down); every job still ends
exactly once and every package downloads from the API host."""

from __future__ import annotations

import io
import itertools
import json
import os
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest
from sqlalchemy import Engine, create_engine, text

from bench.postgres import TempPostgres
from tests.helpers import ROOT

pytestmark = pytest.mark.slow

JOBS = 48
LEASE_S = "3"
SUBNET = "10.231.0"
HOSTS = {"db": 1, "api": 2, "w1": 3, "w2": 4, "test": 254}  # the last one: this process


@dataclass
class Network:
    """The namespaces ``<tag>-<host>`` and the addresses ``10.231.0.N`` of each host; the
    test process (root namespace) is ``test``."""

    tag: str

    def ns(self, host: str) -> str:
        return f"{self.tag}-{host}"

    def ip(self, host: str) -> str:
        return f"{SUBNET}.{HOSTS[host]}"

    def exec(self, host: str) -> list[str]:
        return ["ip", "netns", "exec", self.ns(host)]

    def link(self, host: str) -> str:  # the switch's side of a host's cable
        return f"s{self.tag[-6:]}{HOSTS[host]}"


def _ip(*argv: str) -> None:
    subprocess.run(["ip", *argv], check=True, capture_output=True, timeout=30)


@pytest.fixture
def network() -> Iterator[Network]:
    net = Network(f"as{os.getpid() % 1_000_000}")
    switch = net.ns("sw")
    _ip("netns", "add", switch)
    _ip("-n", switch, "link", "add", "br0", "type", "bridge")
    _ip("-n", switch, "link", "set", "br0", "up")
    try:
        for host, n in HOSTS.items():
            inside = f"h{net.tag[-6:]}{n}"
            _ip("link", "add", inside, "type", "veth", "peer", "name", net.link(host))
            _ip("link", "set", net.link(host), "netns", switch)
            _ip("-n", switch, "link", "set", net.link(host), "master", "br0", "up")
            if host != "test":
                _ip("netns", "add", net.ns(host))
                _ip("link", "set", inside, "netns", net.ns(host))
                _ip("-n", net.ns(host), "link", "set", "lo", "up")
                _ip("-n", net.ns(host), "addr", "add", f"{net.ip(host)}/24", "dev", inside)
                _ip("-n", net.ns(host), "link", "set", inside, "up")
            else:
                _ip("addr", "add", f"{net.ip(host)}/24", "dev", inside)
                _ip("link", "set", inside, "up")
        yield net
    finally:
        subprocess.run(["ip", "link", "del", f"h{net.tag[-6:]}{HOSTS['test']}"],
                       capture_output=True)  # fmt: skip
        for host in [*HOSTS, "sw"]:
            subprocess.run(["ip", "netns", "del", net.ns(host)], capture_output=True)


def _call(url: str, key: str, method: str = "GET", body: Any = None) -> tuple[int, bytes]:
    data = None if body is None else json.dumps(body).encode()
    headers = {"Content-Type": "application/json", "Authorization": f"Bearer {key}"}
    req = urllib.request.Request(url, data=data, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as err:
        return err.code, err.read()


def _cli(*argv: str, prefix: list[str] | None = None, **popen: Any) -> subprocess.Popen[bytes]:
    env = {
        **os.environ,
        "PYTHONUNBUFFERED": "1",
        "ARMSYNTH_RATE_PER_S": "100000",
        "ARMSYNTH_RATE_BURST": "100000",
        "ARMSYNTH_MAX_QUEUED_PER_TENANT": "10000",
    }
    return subprocess.Popen(
        [*(prefix or []), sys.executable, "-m", "service.cli", *argv],
        cwd=ROOT,
        env=env | popen.pop("env", {}),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        **popen,
    )


def _rows(engine: Engine, query: str) -> list[tuple[Any, ...]]:
    with engine.connect() as conn:
        return [tuple(r) for r in conn.execute(text(query))]


def _group_pids(pgid: int) -> set[int]:
    out = subprocess.run(["pgrep", "-g", str(pgid)], capture_output=True, text=True).stdout
    return {int(p) for p in out.split()}


def _wait_ready(api: str, key: str) -> None:
    deadline = time.monotonic() + 60
    while True:
        try:
            if _call(f"{api}/readyz", key)[0] == 200:
                return
        except (urllib.error.URLError, ConnectionError):
            pass
        assert time.monotonic() < deadline, "the API host did not start"
        time.sleep(0.2)


def _stop(processes: list[subprocess.Popen[bytes]]) -> None:
    for p in processes:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in processes:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()


def test_two_worker_hosts_one_killed_every_job_ends_once(network: Network) -> None:
    """200 short jobs through the API host; worker host w1 is killed (SIGKILL, link
    down) while it runs jobs. Every job succeeds exactly once: one end event each, the
    claims matching its attempts, the end written by its last claimer, no two claims of
    a job overlapping a live lease; every package downloads from the API host as a
    zip with its URDF."""
    net = network
    pg = TempPostgres(listen=net.ip("db"), host=net.ip("db"), prefix=tuple(net.exec("db")))
    processes: list[subprocess.Popen[bytes]] = []
    with pg:
        url = pg.create_database("armsynth")
        created = subprocess.run(
            [sys.executable, "-m", "service.cli", "keys", "create", "--tenant", "cells",
             "--database-url", url],
            cwd=ROOT, capture_output=True, text=True, timeout=60, check=True,
        )  # fmt: skip
        key = created.stdout.strip()
        api = f"http://{net.ip('api')}:8000"
        try:
            processes.append(
                _cli("serve", "--host", net.ip("api"), "--port", "8000", "--workers", "0",
                     "--database-url", url, prefix=net.exec("api"),
                     env={"ARMSYNTH_ALLOWED_HOSTS": net.ip("api")})
            )  # fmt: skip
            _wait_ready(api, key)
            workers = {
                host: _cli("worker", "--concurrency", "2", "--database-url", url,
                           "--lease", LEASE_S, prefix=net.exec(host), start_new_session=True)
                for host in ("w1", "w2")
            }  # fmt: skip
            processes += workers.values()
            task = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
            ids = []
            for seed in range(JOBS):
                status, body = _call(
                    f"{api}/v1/jobs", key, "POST", {"task": task, "options": {"seed": seed}}
                )
                assert status == 202, body
                ids.append(json.loads(body)["id"])
            engine = create_engine(url)
            # w1 dies while it holds jobs, after both hosts have done some
            w1_pids = _group_pids(workers["w1"].pid)
            deadline = time.monotonic() + 120
            while True:
                running = _rows(engine, "SELECT lease_owner FROM jobs WHERE status = 'running'")
                on_w1 = [o for (o,) in running if int(str(o).split(":")[1]) in w1_pids]
                ended = _rows(engine, "SELECT count(*) FROM jobs WHERE finished_at IS NOT NULL")
                if on_w1 and ended[0][0] >= 20:
                    break
                assert time.monotonic() < deadline, "w1 never ran a job"
                w1_pids = _group_pids(workers["w1"].pid) or w1_pids
                time.sleep(0.05)
            _ip("-n", net.ns("sw"), "link", "set", net.link("w1"), "down")
            os.killpg(workers["w1"].pid, signal.SIGKILL)
            killed_at = time.time()
            deadline = time.monotonic() + 300
            while _rows(engine, "SELECT count(*) FROM jobs WHERE finished_at IS NULL")[0][0]:
                assert time.monotonic() < deadline, "jobs left unfinished"
                time.sleep(0.5)
            jobs = {
                r[0]: r[1:]
                for r in _rows(engine, "SELECT id, status, attempts, package_bytes FROM jobs")
            }
            events = _rows(engine, "SELECT job_id, action, worker, at FROM job_events ORDER BY id")
            engine.dispose()
            downloads = {}
            for job_id in ids:
                status, body = _call(f"{api}/v1/jobs/{job_id}/package", key)
                names = zipfile.ZipFile(io.BytesIO(body)).namelist() if status == 200 else []
                urdf = "arc_1dof_arm/urdf/arc_1dof_arm.urdf" in names
                downloads[job_id] = (status, len(body), urdf)
        finally:
            _stop(processes)
        assert sorted(jobs) == sorted(ids)
        assert {status for status, _, _ in jobs.values()} == {"succeeded"}
        by_job: dict[str, list[tuple[str, str, float]]] = {}
        for job_id, action, worker, at in events:
            by_job.setdefault(job_id, []).append((action, worker, at))
        retried = 0
        for job_id, (_, attempts, _) in jobs.items():
            log = by_job[job_id]
            claims = [(w, at) for action, w, at in log if action == "claim"]
            ends = [(w, at) for action, w, at in log if action == "succeeded"]
            assert len(claims) == attempts and len(ends) == 1, (job_id, log)
            assert ends[0][0] == claims[-1][0] and ends[0][1] >= claims[-1][1], (job_id, log)
            for (_, earlier), (_, later) in itertools.pairwise(claims):
                assert later - earlier >= float(LEASE_S), (job_id, log)  # the lease ran out
                assert earlier <= killed_at <= later, (job_id, log)
            retried += attempts > 1
        assert retried >= 1  # w1 held jobs when it died, and they were taken up
        assert downloads == {job_id: (200, jobs[job_id][2], True) for job_id in ids}
