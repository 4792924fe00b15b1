"""``python -m bench.web``: the web app in Debian's Chromium (headless, Playwright) on a
real server on loopback.

- **Page load**: each page, from navigation to its content drawn (the page's own marker
  of a finished render), median and max of several loads.
- **Viewer frame rate**: frames drawn per second while a 6-joint arm plays its motion:
  HEBI kit A-2085-06 on the trajectory traced by that kit (``bench/tasks/kit-6dof``),
  its package made as a worker makes one and stored as a finished job,
  over 5 s, at 1400×1000. Headless Chromium here renders WebGL in software
  (SwiftShader, no GPU): a browser with a GPU draws at the display's rate.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.service import start_server
from jobs.db import sqlite_url

ROOT = Path(__file__).resolve().parent.parent
ARGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--enable-unsafe-swiftshader",
]
PAGES = {
    "designer": "#submit",
    "jobs": "#jobs-table tbody tr",
    "catalog": "#part-detail h3",
}


def _six_joint_job(database_url: str) -> str:
    """The kit A-2085-06 arm on its own trajectory, evaluated and packaged as a worker
    would, then recorded as a finished job; its id."""
    from bench.make_tasks import kit_design
    from core.evaluation.solve import evaluate
    from core.export.package import design_document, package_name, write_package, zip_package
    from core.kinematics.prepared import prepare
    from core.model.catalog import get_catalog
    from core.model.serial import to_json
    from core.model.task import parse_task
    from core.search.result import EndCause, SearchStatus
    from jobs.contract import JobResult, JobStatus
    from jobs.db import make_engine
    from jobs.queue import NewJob, Queue

    catalog = get_catalog("hebi-x")
    raw = json.loads((ROOT / "bench" / "tasks" / "kit-6dof.json").read_text())
    task = parse_task(raw)
    design = kit_design("A-2085-06")
    evaluation = evaluate(design, prepare(task, catalog))
    assert evaluation.ok and evaluation.motion is not None, [r.message for r in evaluation.reasons]
    queue = Queue(make_engine(database_url))
    job, _ = queue.enqueue(NewJob("hebi-x", json.dumps(raw), "{}", task.name, None, "bench"))
    claimed = queue.claim("bench")
    assert claimed is not None and claimed.id == job.id
    summary = JobResult(
        design=design.one_line(catalog),
        cost=float(len(design.parts(catalog))),
        status=SearchStatus.OPTIMAL,
        ended_by=EndCause.PROOF,
        verdict="proven optimal: kit A-2085-06, evaluated (not searched)",
        message="kit A-2085-06, evaluated (not searched)",
        motion=evaluation.motion,
    )
    with tempfile.TemporaryDirectory() as tmp:
        root = write_package(Path(tmp) / package_name(task), design, catalog, task, evaluation,
                             to_json(summary))  # fmt: skip
        package = zip_package(root, Path(tmp) / "package.zip")
        queue.finish(job.id, "bench", JobStatus.SUCCEEDED, result=summary,
                     design=design_document(design, catalog, task), package=package)  # fmt: skip
    queue.engine.dispose()
    return job.id


def _wait(page: Any, expression: str, timeout_s: float = 60) -> Any:
    deadline = time.monotonic() + timeout_s
    while not (value := page.evaluate(f"() => ({expression})")):
        if time.monotonic() > deadline:
            raise TimeoutError(expression)
        time.sleep(0.02)
    return value


def measure(url: str, job_id: str, loads: int) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright

    out: dict[str, Any] = {"pages": {}}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        routes = {**PAGES, f"jobs/{job_id}": "#downloads"}
        for route, marker in routes.items():
            times = []
            for _ in range(loads):
                page.goto("about:blank")
                started = time.perf_counter()
                page.goto(f"{url}/#/{route}")
                page.wait_for_selector(marker, timeout=60_000)
                times.append(time.perf_counter() - started)
            out["pages"][route.split("/")[0] if "/" not in route else "job (arm loaded)"] = times
        _wait(page, "window.armsynth && window.armsynth.viewer && window.armsynth.viewer.ready")
        joints = page.evaluate("() => window.armsynth.viewer.joints.length")
        software = page.evaluate("() => window.armsynth.viewer.software")
        page.evaluate("() => window.armsynth.viewer.play()")
        samples = []
        for _ in range(5):
            time.sleep(1.0)
            samples.append(page.evaluate("() => window.armsynth.viewer.fps()"))
        out |= {"joints": joints, "fps": samples, "software": software}
        browser.close()
    return out


def web_benchmark(loads: int = 5) -> dict[str, Any]:
    """Each page's load time in headless Chromium on loopback (``loads`` loads each) and
    the viewer's frame rate; ``text``: the table."""
    with tempfile.TemporaryDirectory() as tmp:
        server, url = start_server(Path(tmp) / "data", workers=1)
        try:
            result = measure(url, _six_joint_job(sqlite_url(Path(tmp) / "data")), loads)
        finally:
            server.terminate()
            server.wait(timeout=60)
    lines = [f"| page (loads of {loads}) | median | max |", "|---|---|---|"]
    for name, times in result["pages"].items():
        lines.append(
            f"| {name} | {1e3 * statistics.median(times):.0f} ms | {1e3 * max(times):.0f} ms |"
        )
    fps = result["fps"]
    lines.append(
        f"\nThe viewer, a {result['joints']}-joint arm playing: {statistics.median(fps)} "
        f"frames/s (median of 5 one-second counts: {fps}; WebGL on the CPU: "
        f"{result['software']})."
    )
    return result | {"text": "\n".join(lines)}


def main() -> int:
    print(web_benchmark()["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
