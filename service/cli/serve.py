"""``armsynth serve``: the API and local workers on the embedded default."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import threading
import time
from types import FrameType

from sqlalchemy.exc import SQLAlchemyError

from core.defaults import DEFAULT_HOST, DEFAULT_PORT
from service.cli.common import EXIT_OK, BadInput, add_database_options, data_dir_of
from service.cli.purge import purge
from worker.pool import WorkerOptions, WorkerPool

log = logging.getLogger(__name__)
RESTART_S = 5.0  # the first wait before local workers that kept dying are started again
RESTART_MOST_S = 300.0


def cmd_serve(args: argparse.Namespace) -> int:
    """The API and local workers: on the embedded default (SQLite in the data directory),
    or on the database that --database-url or $ARMSYNTH_DATABASE_URL names (its schema
    upgraded on start)."""
    import uvicorn

    from service.app import create_app
    from service.protocol import headers_in_time
    from service.settings import load_settings

    data_dir = data_dir_of(args)
    os.environ["ARMSYNTH_DATA_DIR"] = data_dir
    given = {} if args.database_url is None else {"database_url": args.database_url}
    settings = load_settings(data_dir=data_dir, **given)
    app = create_app(settings)
    loopback = args.host in ("127.0.0.1", "::1", "localhost")
    app.state.open_without_keys = loopback or args.insecure
    if not app.state.open_without_keys and not app.state.queue.keys.any():
        raise BadInput(
            f"--host {args.host}: serving beyond this machine needs API keys "
            "(armsynth keys create --tenant NAME) or --insecure"
        )

    def new_pool() -> WorkerPool:
        fresh = WorkerPool(
            settings.database(), args.workers, WorkerOptions(lease_s=settings.lease_s)
        )
        fresh.start()
        return fresh

    pools = [new_pool()]  # the current pool, replaced when it gives up
    watching = threading.Event()

    def supervise() -> None:
        """Replace worker processes that die; when they keep dying and the pool gives
        up, serve is not ready (`/readyz` 503) until a new pool starts, after a wait that
        doubles each time (from `RESTART_S` to `RESTART_MOST_S`); purge hourly."""
        purged = 0.0
        wait_s = RESTART_S
        restart_at: float | None = None
        while not watching.wait(1.0):
            pools[0].check()
            now = time.monotonic()
            if pools[0].failed and restart_at is None:
                restart_at = now + wait_s
                app.state.not_ready = (
                    f"the local workers kept dying and were stopped; new ones start in {wait_s:g} s"
                )
                log.error(
                    "the local workers kept dying: not ready; new ones in %g s",
                    wait_s,
                    extra={"action": "workers_restart_planned"},
                )
            elif restart_at is not None and now >= restart_at:
                restart_at = None
                pools[0] = new_pool()
                app.state.not_ready = None
                wait_s = min(wait_s * 2, RESTART_MOST_S)
                log.warning("local workers started again", extra={"action": "workers_restarted"})
            if time.monotonic() - purged > 3600:
                purged = time.monotonic()
                try:
                    purge(app.state.queue, settings.retention_days)
                except (SQLAlchemyError, OSError):
                    log.warning("purge failed", exc_info=True, extra={"action": "purge_error"})

    supervisor = threading.Thread(target=supervise, name="worker-supervisor", daemon=True)
    supervisor.start()
    print(
        f"armsynth serving on http://{_url_host(args.host)}:{args.port} "
        f"({args.workers} workers, database {_shown(settings.database())}); Ctrl-C stops",
        flush=True,
    )
    server = uvicorn.Server(
        # open event streams would hold a shutdown forever: 5 s, then they are closed
        uvicorn.Config(
            app,
            host=args.host,
            port=args.port,
            log_level="warning",
            timeout_graceful_shutdown=5,
            http=headers_in_time(settings.header_timeout_s),
        )
    )

    def terminated(_signum: int, _frame: FrameType | None) -> None:
        # uvicorn stops on SIGTERM, then raises it again with the handler it found: this
        # one, so the workers are stopped below instead of the process dying at once
        raise SystemExit(0)

    signal.signal(signal.SIGTERM, terminated)
    try:
        server.run()
    except KeyboardInterrupt:
        pass  # uvicorn re-raises the Ctrl-C it handled: a clean stop, not an error
    finally:
        watching.set()
        supervisor.join(timeout=5)
        pools[0].stop()
        pools[0].join(timeout_s=20)
        app.state.evaluations.close()
        print("armsynth stopped", flush=True)
    return EXIT_OK


def _url_host(host: str) -> str:
    """A host as a URL writes it: an IPv6 address in brackets."""
    return f"[{host}]" if ":" in host else host


def _shown(url: str) -> str:
    """A database URL without its password."""
    from sqlalchemy import make_url

    return make_url(url).render_as_string(hide_password=True)


def add_serve_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    serve = commands.add_parser("serve", help="run the API and local workers")
    serve.add_argument("--host", default=DEFAULT_HOST)
    serve.add_argument("--port", type=int, default=DEFAULT_PORT)
    serve.add_argument("--workers", type=int, default=2, help="local worker processes")
    serve.add_argument(
        "--insecure", action="store_true", help="serve beyond loopback without API keys"
    )
    add_database_options(serve)
    serve.set_defaults(func=cmd_serve)
