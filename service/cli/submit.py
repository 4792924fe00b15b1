"""``armsynth submit``: a task to a running service over HTTP; with --wait, its progress
and its package."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from core.defaults import DEFAULT_CATALOG, DEFAULT_TIME_LIMIT_S
from service.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    add_server_options,
    http_request,
    read_json,
)

JSON = {"Content-Type": "application/json"}


def catalog_ref(given: str) -> str | dict[str, str]:
    """A catalog as a job names it: ``NAME``, or ``NAME@VERSION`` as {name, version}."""
    name, at, version = given.partition("@")
    return {"name": name, "version": version} if at else given


def _figure(value: float | None) -> str:
    """A cost or bound as printed: '—' before there is one."""
    return "—" if value is None else f"{value:g}"


def cmd_submit(args: argparse.Namespace) -> int:
    """Submit a task to a running service; with --wait, follow it and fetch the package."""
    task = read_json(args.task, "task")
    body = {
        "task": task,
        "catalog": catalog_ref(args.catalog),
        "options": {"epsilon": args.epsilon, "time_limit": args.time_limit, "seed": args.seed},
    }
    base = args.url.rstrip("/")
    answer = http_request(args, "/v1/jobs", "POST", json.dumps(body).encode(), JSON)
    if answer.status != 202:
        print(f"error: {answer.problem()}", file=sys.stderr)
        return EXIT_BAD_INPUT
    headers, job = answer.headers, json.loads(answer.body)
    location = headers.get("Location") or headers.get("location") or f"/v1/jobs/{job['id']}"
    print(f"job {job['id']} {job['status']}  {base}{location}", flush=True)
    if not args.wait:
        return EXIT_OK
    tag = ""
    while job["status"] in ("queued", "running"):
        time.sleep(1.0)
        answer = http_request(args, location, headers={"If-None-Match": tag})
        if answer.status == 304:
            continue
        job = json.loads(answer.body)
        tag = answer.headers.get("ETag") or answer.headers.get("etag") or ""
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
    package = http_request(args, f"{location}/package")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{job['task_name']}-{job['id'][:8]}.zip"
    target.write_bytes(package.body)
    print(f"package  {target}")
    for note in result.get("notes") or ():
        print(f"note     {note['message']}")
    return EXIT_OK


def add_submit_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    submit = commands.add_parser("submit", help="submit a task to a running service")
    submit.add_argument("task")
    add_server_options(submit)
    submit.add_argument(
        "--catalog",
        default=DEFAULT_CATALOG,
        help="a shipped catalog or one pushed (NAME, or NAME@VERSION)",
    )
    submit.add_argument("--epsilon", type=float, default=0.0)
    submit.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT_S)
    submit.add_argument("--seed", type=int, default=0)
    submit.add_argument("--wait", action="store_true", help="follow the job to its end")
    submit.add_argument("--out", default="out", help="where --wait puts the package")
    submit.set_defaults(func=cmd_submit)
