"""The armsynth command line, run as a real process."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import ROOT, serve_command

pytestmark = pytest.mark.slow  # each runs the command line, a server or an oracle

KIT_05 = ROOT / "parts_catalog" / "hebi-x" / "kits" / "A-2085-05.json"
KIT_03 = ROOT / "parts_catalog" / "hebi-x" / "kits" / "A-2085-03.json"
PICK = ROOT / "examples" / "pick-place.json"


def _run(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "service.cli", *args],
        capture_output=True,
        text=True,
        input=stdin,
        cwd=ROOT,
        timeout=120,
        check=False,
    )


def test_evaluate_exits_0_when_the_design_does_the_task() -> None:
    """Kit A-2085-05 does the pick-and-place example: exit 0, verdict OK."""
    result = _run("evaluate", str(KIT_05), str(PICK))
    assert result.returncode == 0, result.stderr
    assert "verdict  OK" in result.stdout


def test_evaluate_exits_1_and_says_why_when_it_does_not() -> None:
    """Kit A-2085-03 cannot do it: exit 1 with the reason in the report."""
    result = _run("evaluate", str(KIT_03), str(PICK))
    assert result.returncode == 1
    assert "unreachable" in result.stdout


def test_evaluate_json_is_the_evaluation() -> None:
    """--json prints the evaluation as JSON with its verdict."""
    result = _run("evaluate", str(KIT_05), str(PICK), "--json")
    data = json.loads(result.stdout)
    assert data["ok"] is True and data["frames_total"] == 20


def test_evaluate_exits_2_on_a_bad_design_naming_the_field() -> None:
    """An actuator on an actuator: exit 2, field parts.2 named, no traceback."""
    design = json.dumps({"parts": ["base-plate", "X5-4", "X5-9"]})
    result = _run("evaluate", "-", str(PICK), stdin=design)
    assert result.returncode == 2
    assert "parts.2" in result.stderr and "Traceback" not in result.stderr


def test_evaluate_exits_2_on_a_missing_file(tmp_path: Path) -> None:
    """A task file that does not exist is a bad input, said plainly."""
    result = _run("evaluate", str(KIT_05), str(tmp_path / "nope.json"))
    assert result.returncode == 2
    assert "cannot read task file" in result.stderr


def test_catalog_show_lists_the_parts() -> None:
    """catalog show hebi-x lists every actuator with its ratings."""
    result = _run("catalog", "show", "hebi-x")
    assert result.returncode == 0
    assert "X8-16" in result.stdout and "peak 44 N·m" in result.stdout


def test_a_bad_option_names_its_field_on_the_command_line(tmp_path: Path) -> None:
    """armsynth design with a zero time limit: exit 2, options.time_limit_s named."""
    result = _run(
        "design",
        str(ROOT / "examples" / "arc-1dof.json"),
        "--time-limit",
        "0",
        "--out",
        str(tmp_path / "out"),
    )
    assert result.returncode == 2
    assert "options.time_limit_s: must be > 0" in result.stderr


def test_a_bad_setting_is_named_by_its_variable(tmp_path: Path) -> None:
    """ARMSYNTH_LEASE_S=abc and =-5: serve refuses to start (exit 2) naming the variable
    and the problem, not a bare ValueError."""
    import os

    for value, problem in (("abc", "valid number"), ("-5", "greater than or equal to 1")):
        env = {**os.environ, "ARMSYNTH_LEASE_S": value}
        r = subprocess.run(
            [sys.executable, "-m", "service.cli", "serve", "--data-dir", str(tmp_path)],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert r.returncode == 2 and "ARMSYNTH_LEASE_S" in r.stderr and problem in r.stderr
        assert "Traceback" not in r.stderr


def test_the_worker_reads_its_lease_from_the_settings_as_serve_does(tmp_path: Path) -> None:
    """armsynth worker with ARMSYNTH_LEASE_S=-5 and no --lease: exit 2 naming the variable
    (it is read, not ignored)."""
    import os

    r = subprocess.run(
        [sys.executable, "-m", "service.cli", "worker", "--burst", "--data-dir", str(tmp_path)],
        cwd=ROOT,
        env={**os.environ, "ARMSYNTH_LEASE_S": "-5"},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert "ARMSYNTH_LEASE_S" in r.stderr and "greater than or equal to 1" in r.stderr


def test_purge_reports_what_it_deleted(tmp_path: Path) -> None:
    """armsynth purge on a fresh data directory: nothing to delete, said so, exit 0."""
    r = _run("purge", "--older-than-days", "7", "--data-dir", str(tmp_path))
    assert (r.returncode, r.stdout.strip()) == (
        0,
        "purged 0 jobs (and their packages) that ended over 7 days ago",
    )


def test_a_reader_that_goes_away_ends_the_command_quietly() -> None:
    """`armsynth catalog show hebi-x | true`: the reader is gone before the first line
    is written; exit 0 and no traceback."""
    with subprocess.Popen(
        [sys.executable, "-m", "service.cli", "catalog", "show", "hebi-x"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as p:
        assert p.stdout is not None and p.stderr is not None
        p.stdout.close()
        errors = p.stderr.read().decode()
        code = p.wait(timeout=60)
    assert (code, errors) == (0, "")


def test_libraries_info_lines_are_held_back_at_info_level() -> None:
    """With the logs at INFO, TOPP-RA's, Alembic's and numba's INFO lines are not written."""
    import logging

    from worker.logs import QUIET, setup_logging

    setup_logging(logging.INFO)
    try:
        levels = {name: logging.getLogger(name).getEffectiveLevel() for name in QUIET}
    finally:
        setup_logging(logging.WARNING)
    assert levels == dict.fromkeys(QUIET, logging.WARNING)


def test_serve_on_ipv6_loopback_prints_its_url_and_answers_there(tmp_path: Path) -> None:
    """serve --host ::1: it prints http://[::1]:PORT and answers /healthz there."""
    import socket
    import urllib.request

    with socket.socket(socket.AF_INET6) as s:
        s.bind(("::1", 0))
        port = s.getsockname()[1]
    serve = subprocess.Popen(
        serve_command(tmp_path / "data", port, 0, "--host", "::1"),
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert serve.stdout is not None
        line = serve.stdout.readline()
        url = f"http://[::1]:{port}"
        status = 0
        for _ in range(100):
            try:
                with urllib.request.urlopen(f"{url}/healthz", timeout=5) as r:
                    status = r.status
                    break
            except OSError:
                time.sleep(0.1)
    finally:
        serve.terminate()
        serve.wait(timeout=30)
        if serve.stdout is not None:
            serve.stdout.close()
    assert line.startswith(f"armsynth serving on {url} ")
    assert status == 200
