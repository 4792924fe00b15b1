"""``armsynth serve``: the API and local workers on the embedded default."""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import signal

from service.cli.common import EXIT_OK, data_dir_of
from worker.main import WorkerOptions, worker_process


def cmd_serve(args: argparse.Namespace) -> int:
    """The API and local workers on the embedded default (SQLite in the data directory)."""
    import uvicorn

    from service.app import create_app
    from service.settings import Settings

    data_dir = data_dir_of(args)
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


def add_serve_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    serve = commands.add_parser("serve", help="run the API and local workers")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--workers", type=int, default=2, help="local worker processes")
    serve.add_argument(
        "--data-dir", help="database and packages (default $ARMSYNTH_DATA_DIR or ./data)"
    )
    serve.set_defaults(func=cmd_serve)
