"""Synchronous evaluations through a real server: a dead pool process, a time bound."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path
from typing import Any

import pytest

from tests.helpers import ROOT, WELD_SEAM_PARTS
from tests.test_e2e import Service, _call

pytestmark = pytest.mark.slow


def _body() -> dict[str, Any]:
    task = json.loads((ROOT / "examples" / "weld-seam.json").read_text())
    return {"task": task, "design": {"parts": list(WELD_SEAM_PARTS)}}


def _pool_processes(server: subprocess.Popen[bytes]) -> list[int]:
    """The server's evaluation processes (its children but the resource tracker)."""
    found = subprocess.run(
        ["pgrep", "-P", str(server.pid)], capture_output=True, text=True, check=False
    ).stdout.split()
    pids = []
    for pid in found:
        command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        if "resource_tracker" not in command:
            pids.append(int(pid))
    return pids


def test_a_killed_evaluation_process_is_replaced(tmp_path: Path) -> None:
    """kill -9 the pool's processes after an evaluation: the next evaluations answer 200
    again (the one that met the dead pool, if any, a 503 with Retry-After)."""
    service = Service(tmp_path / "data")
    try:
        url = f"{service.url}/v1/evaluations"
        assert _call(url, "POST", _body())[0] == 200
        pids = _pool_processes(service.server)
        assert pids
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        statuses = [_call(url, "POST", _body())[0] for _ in range(3)]
    finally:
        service.stop()
    assert statuses[1:] == [200, 200] and statuses[0] in (200, 503)


def test_an_evaluation_past_the_server_s_bound_is_a_422_naming_the_task(tmp_path: Path) -> None:
    service = Service(tmp_path / "data", env={"ARMSYNTH_MAX_EVALUATION_S": "0.001"})
    try:
        status, problem = _call(f"{service.url}/v1/evaluations", "POST", _body())
    finally:
        service.stop()
    assert status == 422
    assert [e["field"] for e in problem["errors"]] == ["task"]
