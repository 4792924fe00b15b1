"""``armsynth serve``, ``armsynth worker`` and ``armsynth submit``."""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import signal
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

from core.cli.common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, read_json
from worker.main import WorkerOptions, run_workers, worker_process


def _data_dir(args: argparse.Namespace) -> str:
    return str(Path(args.data_dir or os.environ.get("ARMSYNTH_DATA_DIR", "data")).resolve())


def cmd_serve(args: argparse.Namespace) -> int:
    """The API and local workers on the embedded default (SQLite in the data directory)."""
    import uvicorn

    from service.app import create_app
    from service.settings import Settings

    data_dir = _data_dir(args)
    os.environ["ARMSYNTH_DATA_DIR"] = data_dir
    settings = Settings(data_dir=data_dir)
    app = create_app(settings)
    context = mp.get_context("spawn")
    options = WorkerOptions(lease_s=settings.lease_s)
    workers = [
        context.Process(target=worker_process, args=(data_dir, i, options), daemon=False)
        for i in range(args.workers)
    ]
    for p in workers:
        p.start()
    print(
        f"armsynth serving on http://{args.host}:{args.port} "
        f"({args.workers} workers, data in {data_dir}); Ctrl-C stops",
        flush=True,
    )
    server = uvicorn.Server(
        uvicorn.Config(app, host=args.host, port=args.port, log_level="warning")
    )
    try:
        server.run()
    except KeyboardInterrupt:
        pass  # uvicorn re-raises the Ctrl-C it handled: a clean stop, not an error
    finally:
        for p in workers:
            if p.pid is not None and p.is_alive():
                os.kill(p.pid, signal.SIGTERM)
        for p in workers:
            p.join(timeout=10)
            if p.is_alive():
                p.kill()
        print("armsynth stopped", flush=True)
    return EXIT_OK


def cmd_worker(args: argparse.Namespace) -> int:
    """Worker processes that claim jobs from the data directory's queue."""
    run_workers(
        _data_dir(args), args.concurrency, WorkerOptions(lease_s=args.lease, burst=args.burst)
    )
    return EXIT_OK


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
            f"{p.get('evaluations', 0)}  best {p.get('best_cost')}  lower bound "
            f"{p.get('lower_bound')}",
            flush=True,
        )
    if job["status"] != "succeeded":
        print(f"job {job['status']}: {job.get('error') or ''}")
        return EXIT_FAILED
    result = job["result"]
    print(f"design   {result['design']}\ncost     {result['cost']}\ngap      {result['gap']}")
    status, _, raw = _request(f"{base}{location}/package")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{job['id']}.zip"
    target.write_bytes(raw)
    print(f"package  {target}")
    return EXIT_OK


def add_service_commands(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    serve = commands.add_parser("serve", help="run the API and local workers")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--workers", type=int, default=2, help="local worker processes")
    serve.add_argument(
        "--data-dir", help="database and packages (default $ARMSYNTH_DATA_DIR or ./data)"
    )
    serve.set_defaults(func=cmd_serve)
    worker = commands.add_parser("worker", help="run worker processes")
    worker.add_argument("--concurrency", type=int, default=1)
    worker.add_argument("--data-dir")
    worker.add_argument("--lease", type=float, default=15.0, help="lease length (s)")
    worker.add_argument("--burst", action="store_true", help="stop when the queue is empty")
    worker.set_defaults(func=cmd_worker)
    submit = commands.add_parser("submit", help="submit a task to a running service")
    submit.add_argument("task")
    submit.add_argument("--url", default="http://127.0.0.1:8000")
    submit.add_argument("--catalog", default="hebi-x")
    submit.add_argument("--epsilon", type=float, default=0.0)
    submit.add_argument("--time-limit", type=float, default=60.0)
    submit.add_argument("--seed", type=int, default=0)
    submit.add_argument("--wait", action="store_true", help="follow the job to its end")
    submit.add_argument("--out", default="out", help="where --wait puts the package")
    submit.set_defaults(func=cmd_submit)
