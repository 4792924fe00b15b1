"""``armsynth submit``: a task to a running service over HTTP; with --wait, its progress
and its package."""

from __future__ import annotations

import argparse
import json
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

from core.defaults import DEFAULT_CATALOG, DEFAULT_TIME_LIMIT_S, DEFAULT_URL
from service.cli.common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, read_json


def _request(
    url: str, method: str = "GET", body: Any = None, headers: dict[str, str] | None = None
) -> tuple[int, dict[str, str], bytes]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        url,
        data=data,
        method=method,
        headers={"Content-Type": "application/json", **(headers or {})},
    )
    try:
        with urllib.request.urlopen(req, timeout=30) as resp:
            return resp.status, dict(resp.headers), resp.read()
    except urllib.error.HTTPError as err:
        return err.code, dict(err.headers), err.read()


def _figure(value: float | None) -> str:
    """A cost or bound as printed: '—' before there is one."""
    return "—" if value is None else f"{value:g}"


def cmd_submit(args: argparse.Namespace) -> int:
    """Submit a task to a running service; with --wait, follow it and fetch the package."""
    task = read_json(args.task, "task")
    body = {
        "task": task,
        "catalog": args.catalog,
        "options": {"epsilon": args.epsilon, "time_limit": args.time_limit, "seed": args.seed},
    }
    base = args.url.rstrip("/")
    try:
        status, headers, raw = _request(f"{base}/v1/jobs", "POST", body)
    except urllib.error.URLError as exc:
        print(f"error: cannot reach {base}: {exc.reason}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if status != 202:
        problem = json.loads(raw or b"{}")
        print(
            f"error: {problem.get('title', status)}: {problem.get('detail', '')}", file=sys.stderr
        )
        return EXIT_BAD_INPUT
    job = json.loads(raw)
    location = headers.get("Location") or headers.get("location") or f"/v1/jobs/{job['id']}"
    print(f"job {job['id']} {job['status']}  {base}{location}", flush=True)
    if not args.wait:
        return EXIT_OK
    tag = ""
    while job["status"] in ("queued", "running"):
        time.sleep(1.0)
        status, headers, raw = _request(f"{base}{location}", headers={"If-None-Match": tag})
        if status == 304:
            continue
        job = json.loads(raw)
        tag = headers.get("ETag") or headers.get("etag") or ""
        p = job.get("progress") or {}
        print(
            f"  {job['status']:9s} {p.get('elapsed_s', 0):6.1f}s  evaluations "
            f"{p.get('evaluations', 0)}  best {_figure(p.get('best_cost'))}  lower bound "
            f"{_figure(p.get('lower_bound'))}",
            flush=True,
        )
    verdict = job.get("verdict") or ""
    if job["status"] != "succeeded":
        print(f"job {job['status']}" + (f" ({verdict})" if verdict else "") + ":")
        print(f"  {job.get('error') or ''}")
        return EXIT_FAILED
    result = job["result"]
    print(f"design   {result['design']}\ncost     {_figure(result['cost'])}")
    if result.get("base"):
        print(f"base     {result['base']['message']}")
    segments = (result.get("motion") or {}).get("segments") or []
    if len(segments) > 1:
        listed = ", ".join(f"{s['name']} {s['duration_s']:.2f} s" for s in segments)
        print(f"cycle    {result['motion']['cycle_time_s']:.2f} s: {listed}")
    print(f"verdict  {verdict}")
    status, _, raw = _request(f"{base}{location}/package")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{job['task_name']}-{job['id'][:8]}.zip"
    target.write_bytes(raw)
    print(f"package  {target}")
    for note in result.get("notes") or ():
        print(f"note     {note['message']}")
    return EXIT_OK


def add_submit_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    submit = commands.add_parser("submit", help="submit a task to a running service")
    submit.add_argument("task")
    submit.add_argument("--url", default=DEFAULT_URL)
    submit.add_argument("--catalog", default=DEFAULT_CATALOG)
    submit.add_argument("--epsilon", type=float, default=0.0)
    submit.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT_S)
    submit.add_argument("--seed", type=int, default=0)
    submit.add_argument("--wait", action="store_true", help="follow the job to its end")
    submit.add_argument("--out", default="out", help="where --wait puts the package")
    submit.set_defaults(func=cmd_submit)
