"""The web app in a real browser: Debian's Chromium, headless, driven by Playwright,
against a real `armsynth serve` with a real worker. Each test also holds that the page
logged no error and sent no request beyond the server's origin; each saves screenshots
to ``out/screenshots/``."""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys
import time
import urllib.request
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from playwright.sync_api import Browser, Page, sync_playwright

from core.model.catalog import Catalog
from core.model.design import Design
from tests.helpers import ROOT, fk_frames, task_json, tiny_3r_frames
from tests.test_e2e import Service

pytestmark = pytest.mark.slow

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--enable-unsafe-swiftshader",  # WebGL without a GPU
]
SHOTS = ROOT / "out" / "screenshots"


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    s = Service(tmp_path_factory.mktemp("web") / "data")
    s.start_workers(1)
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        try:
            yield b
        finally:
            b.close()


@dataclass
class Watched:
    """A page and what it did that it should not: errors logged, requests elsewhere."""

    page: Page
    origin: str
    errors: list[str] = field(default_factory=list)
    foreign: list[str] = field(default_factory=list)

    def shot(self, name: str) -> None:
        SHOTS.mkdir(parents=True, exist_ok=True)
        self.page.screenshot(path=str(SHOTS / f"{name}.png"), full_page=True)
        # (Chromium leaves a page taller than its viewport scrolled after a full-page
        # shot, and moves it back at the next pointer press: a click would miss)
        self.page.evaluate("() => window.scrollTo(0, 0)")

    def js(self, expression: str) -> Any:
        return self.page.evaluate(f"() => ({expression})")

    def wait(self, expression: str, timeout_s: float = 60) -> Any:
        """The expression's value once it is truthy (polled: the page's CSP forbids the
        eval that Playwright's own wait_for_function needs)."""
        deadline = time.monotonic() + timeout_s
        while not (value := self.js(expression)):
            assert time.monotonic() < deadline, f"never true: {expression}"
            time.sleep(0.1)
        return value


def _watch(browser: Browser, origin: str) -> Iterator[Watched]:
    context = browser.new_context(viewport={"width": 1400, "height": 900}, accept_downloads=True)
    page = context.new_page()
    w = Watched(page, origin)
    page.on("console", lambda m: w.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: w.errors.append(str(e)))
    page.on(
        "request",
        lambda r: None if r.url.startswith((origin, "blob:", "data:")) else w.foreign.append(r.url),
    )
    try:
        yield w
    finally:
        context.close()


@pytest.fixture
def web(browser: Browser, server: Service) -> Iterator[Watched]:
    yield from _watch(browser, server.url)


def _clean(w: Watched) -> tuple[list[str], list[str]]:
    return w.errors, w.foreign


def _fill(w: Watched, path: str, value: float | str) -> None:
    w.page.fill(f"[data-path='{path}']", str(value))


def _job_page_done(w: Watched, server: Service, task: dict[str, Any], catalog: str) -> Any:
    """Submit a job of ``task`` on ``catalog`` through the API, open its page and wait for
    it to end there; the job as the API answered."""
    body = json.dumps({"task": task, "catalog": catalog, "options": {"time_limit": 60}})
    request = urllib.request.Request(
        f"{server.url}/v1/jobs", data=body.encode(), headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(request, timeout=30) as r:
        job = json.loads(r.read())
    w.page.goto(f"{server.url}/#/jobs/{job['id']}")
    _statuses_until(w, lambda s: s in ("succeeded", "failed", "cancelled"))
    return job


def _submit(w: Watched) -> None:
    """Submit the designer's task once the server has answered for its latest state (its
    problems shown beside the inputs move the button until then)."""
    w.wait(
        "window.armsynth.designer.errors().length === 0 && window.armsynth.designer.settled()"
        " && window.armsynth.designer.serverErrors().length === 0"
    )
    w.page.click("#submit")


def _package(url: str) -> zipfile.ZipFile:
    with urllib.request.urlopen(url, timeout=30) as r:
        return zipfile.ZipFile(io.BytesIO(r.read()))


def _statuses_until(w: Watched, done: Callable[[str], bool], timeout_s: float = 120) -> list[str]:
    seen: list[str] = []
    deadline = time.monotonic() + timeout_s
    while True:
        status = w.page.inner_text("#job-status")
        if not seen or seen[-1] != status:
            seen.append(status)
        if done(status):
            return seen
        assert time.monotonic() < deadline, f"the job stayed {status}"
        time.sleep(0.05)


def test_a_task_designed_from_primitives_runs_and_its_arm_is_seen_doing_it(
    web: Watched, server: Service, tmp_path: Path
) -> None:
    """Designer → an arc of 8 frames from the form → submit → the job page follows it to
    succeeded → the viewer has loaded every joint of the package's URDF, and at a chosen
    time its tool point is the package's forward kinematics there (within 1 mm); the
    page lists the result's design notes; the zip downloads."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    page.click("[data-field='trajectories.0'] .remove")
    page.click("[data-add='arc']")
    for path, value in {
        "name": "arc-from-the-form",
        "trajectories.0.n": 8,
        "trajectories.0.center.0": 0.3,
        "trajectories.0.center.1": 0,
        "trajectories.0.center.2": 0.1,
        "trajectories.0.radius": 0.06,
        "trajectories.0.start_deg": 0,
        "trajectories.0.end_deg": 90,
        "options.time_limit": 40,
    }.items():
        _fill(web, path, value)
    task = web.wait(
        "window.armsynth.designer.errors().length === 0 && window.armsynth.designer.task()"
    )
    assert [len(t["frames"]) for t in task["trajectories"]] == [8]
    web.shot("designer")
    _submit(web)
    page.wait_for_url("**/#/jobs/*")
    job_id = page.url.rsplit("/", 1)[1]
    seen = _statuses_until(web, lambda s: s in ("succeeded", "failed", "cancelled"))
    joints = web.wait(
        "window.armsynth.viewer && window.armsynth.viewer.ready && window.armsynth.viewer.joints"
    )
    archive = _package(f"{server.url}/v1/jobs/{job_id}/package")
    top = archive.namelist()[0].split("/")[0]
    urdf = tmp_path / "arm.urdf"
    urdf.write_bytes(archive.read(f"{top}/urdf/{top}.urdf"))
    model = pin.buildModelFromUrdf(str(urdf))
    rows = [line.split(",") for line in archive.read(f"{top}/motion.csv").decode().splitlines()]
    header, samples = rows[0], np.array([[float(v) for v in r[1:]] for r in rows[1:]])
    duration = float(samples[-1, 0])
    t = 0.37 * duration
    q = np.zeros(model.nq)
    for k, name in enumerate(h for h in header if h.startswith("joint_")):
        column = np.interp(t, samples[:, 0], samples[:, header.index(name) - 1])
        q[model.joints[model.getJointId(name)].idx_q] = column
        assert k < model.nq
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    expected = data.oMf[model.getFrameId("tcp")].translation
    shown = np.array(web.js(f"window.armsynth.viewer.tcpAt({t})"))
    web.js("window.scrollTo(0, 0)")
    view_bottom = web.js("document.querySelector('#arm-view').getBoundingClientRect().bottom")
    beside = web.js("document.querySelector('#key-figures').getBoundingClientRect().top")
    aligned = web.js(
        "[...document.querySelectorAll('#bom th, #joint-loads th')].every((th, _, all) => {"
        " const table = th.closest('table'); const col = th.cellIndex;"
        " const cell = table.tBodies[0].rows[0].cells[col];"
        " return getComputedStyle(th).textAlign === getComputedStyle(cell).textAlign; })"
    )
    web.shot("job-finished")  # the arm drawn at that time
    shown_notes = web.js(
        "[...document.querySelectorAll('#design-notes li')].map((li) => li.textContent)"
    )
    with urllib.request.urlopen(f"{server.url}/v1/jobs/{job_id}") as answer:
        notes = [n["message"] for n in json.load(answer)["result"]["notes"]]
    with page.expect_download() as download:
        page.click("#downloads button:first-child")
    saved = tmp_path / "download.zip"
    download.value.save_as(saved)
    assert seen[-1] == "succeeded" and "running" in seen
    assert sorted(joints) == sorted(model.names[1:])
    assert float(np.linalg.norm(shown - expected)) < 1e-3
    assert shown_notes == notes and any("part count ties" in n for n in notes)
    assert view_bottom <= 900 and beside < view_bottom  # the arm and its figures first
    assert aligned  # each header sits over its column's values
    assert zipfile.ZipFile(saved).namelist() == archive.namelist()
    assert _clean(web) == ([], [])


def test_a_bad_field_shows_its_error_beside_it_and_holds_the_submission(
    web: Watched, server: Service
) -> None:
    """A negative position tolerance: 'must be > 0' beside that field, the submit button
    disabled, the JSON panel listing it; fixed, all clear. Broken JSON says so."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    _fill(web, "tolerance.position", -1)
    beside = page.inner_text("[data-field='tolerance.position'] .error")
    listed = page.inner_text("#json-errors")
    blocked = page.is_disabled("#submit")
    web.shot("designer-error")
    _fill(web, "tolerance.position", 0.002)
    cleared = page.inner_text("[data-field='tolerance.position'] .error")
    page.fill("#task-json", "{ not json")
    broken = web.wait("document.querySelector('#json-errors').textContent")
    assert (beside, listed, blocked, cleared) == (
        "must be > 0",
        "tolerance.position: must be > 0",
        True,
        "",
    )
    assert broken.startswith("task: not JSON")
    assert _clean(web) == ([], [])


def test_a_running_job_is_cancelled_from_its_page_and_listed_so(
    web: Watched, server: Service
) -> None:
    """The window example from the designer's example button, submitted, cancelled while
    it runs: the page shows cancelled and says one thing of it (what it had found, not
    packaged, or that nothing was scored; never a "closest:" it does not show), and the
    jobs page filtered by 'cancelled' lists it."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.click("[data-example='window-seal']")
    web.wait("window.armsynth.designer.task().name === 'window-seal'")
    _fill(web, "options.time_limit", 120)
    page.wait_for_selector("#submit:not([disabled])")
    _submit(web)
    page.wait_for_url("**/#/jobs/*")
    job_id = page.url.rsplit("/", 1)[1]
    _statuses_until(web, lambda s: s == "running")
    web.shot("job-running")
    page.click("#cancel")
    seen = _statuses_until(web, lambda s: s in ("succeeded", "failed", "cancelled"), timeout_s=20)
    said = web.wait(
        "document.querySelector('#key-figures') && document.querySelector('#key-figures').innerText"
    )
    web.shot("job-cancelled")
    page.goto(f"{server.url}/#/jobs")
    page.wait_for_selector(f"tr[data-job='{job_id}']")
    page.select_option("#status-filter", "cancelled")
    web.wait(
        "[...document.querySelectorAll('#jobs-table tbody tr')]"
        ".every(r => r.querySelector('.status')?.textContent === 'cancelled')"
    )
    listed = web.js(
        "[...document.querySelectorAll('#jobs-table tbody tr')].map(r => r.dataset.job)"
    )
    web.shot("jobs")
    assert seen[-1] == "cancelled" and job_id in listed
    if said.startswith("no design"):  # cancelled before a design was found
        assert "It was cancelled before a partial design was scored" in said
    else:  # after one: the page says it was found and is not packaged
        assert said.startswith("not proven (gap ") and "it was cancelled" in said
        assert "the design it had found is not packaged" in said
    assert "closest:" not in said
    assert _clean(web) == ([], [])


def test_a_job_without_a_design_shows_its_closest_one_and_the_frames_it_misses(
    web: Watched, server: Service
) -> None:
    """A line 3 m away, 8 s to search: the job fails; its page says why it ended, names the
    closest partial design and lists the line's 5 frames as missed, as one range (all
    out of reach), the view above the fold with the closest arm drawn in it."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    for path, value in {
        "trajectories.0.n": 5,
        "trajectories.0.a.0": 3,
        "trajectories.0.b.0": 3,
        "options.time_limit": 8,
    }.items():
        _fill(web, path, value)
    web.wait("window.armsynth.designer.errors().length === 0")
    _submit(web)
    page.wait_for_url("**/#/jobs/*")
    seen = _statuses_until(web, lambda s: s in ("succeeded", "failed", "cancelled"))
    page.wait_for_selector("#missed")
    missed = web.js(
        "[...document.querySelectorAll('#missed tbody tr')].map((r) => r.cells[1].textContent)"
    )
    closest = page.inner_text("#closest")
    verdict = page.inner_text("#result-verdict")
    arm = web.wait("window.armsynth.closest && window.armsynth.closest")
    view_bottom = web.js("document.querySelector('#arm-view').getBoundingClientRect().bottom")
    web.shot("job-failed")
    assert (seen[-1], missed, closest.startswith("base-plate")) == ("failed", ["0–4"], True)
    assert view_bottom <= web.js("window.innerHeight")
    # the closest arm drawn, one joint per actuator of its design (HEBI's X-series)
    assert arm == {"shown": True, "joints": len(re.findall(r"\bX\d-\d+\b", closest))}
    assert verdict == "no design: the time limit ran out"
    assert _clean(web) == ([], [])


def test_the_catalog_page_shows_every_part_and_the_kits(web: Watched, server: Service) -> None:
    """As many part rows as the API has parts, the five kits, and a part's preview."""
    page = web.page
    with urllib.request.urlopen(f"{server.url}/v1/catalogs/hebi-x", timeout=30) as r:
        parts = json.loads(r.read())["parts"]
    page.goto(f"{server.url}/#/catalog")
    page.wait_for_selector("#parts tbody tr")
    page.click("tr[data-part='welding-torch']")
    page.wait_for_selector("#part-detail h3")
    counts = web.js(
        "[document.querySelectorAll('#parts tbody tr').length, "
        "document.querySelectorAll('#kits tbody tr').length]"
    )
    title = page.inner_text("#part-detail h3")
    web.shot("catalog")
    assert (counts, title) == ([len(parts), 5], "Welding torch, 22.5° swan neck")
    assert _clean(web) == ([], [])


def test_the_catalog_page_says_a_link_is_cut_to_length(web: Watched, server: Service) -> None:
    """In hebi-x-cut, a cut link's detail gives its range and what a metre adds."""
    page = web.page
    page.goto(f"{server.url}/#/catalog")
    page.wait_for_selector("#parts tbody tr")
    page.select_option("#catalog-select", "hebi-x-cut")
    page.wait_for_selector("tr[data-part='link-cut-90']")
    page.click("tr[data-part='link-cut-90']")
    page.wait_for_selector("#part-detail li.cut")
    said = page.inner_text("#part-detail li.cut")
    web.shot("catalog-cut")
    assert said == "cut to length from 0.1 to 0.6 m (shown at the shortest; +100 and +0.4 kg per m)"
    assert _clean(web) == ([], [])


def test_with_api_keys_the_app_asks_for_one_and_works_with_it(
    browser: Browser, tmp_path: Path
) -> None:
    """A server with a key: the jobs page says it needs one; the key entered in the
    dialog, the page lists jobs, a job submitted from the designer opens, and its cancel
    works (the streams and downloads carry the key too)."""
    data = tmp_path / "data"
    key = subprocess.run(
        [sys.executable, "-m", "service.cli", "keys", "create", "--tenant", "web",
         "--data-dir", str(data)],
        cwd=ROOT, capture_output=True, text=True, check=True, timeout=60,
    ).stdout.strip()  # fmt: skip
    server = Service(data)
    try:
        watched = _watch(browser, server.url)
        web = next(watched)
        page = web.page
        page.goto(f"{server.url}/#/jobs")
        asked = web.wait(
            "!document.querySelector('#notice').hidden"
            " && document.querySelector('#notice').textContent"
        )
        web.errors.clear()  # the 401 the browser logs for the first try
        page.click("#key-button")
        page.fill("#key-input", key)
        page.click("#key-save")
        page.wait_for_selector("#jobs-table")
        page.goto(f"{server.url}/#/designer")
        page.wait_for_selector("#submit:not([disabled])")
        _submit(web)
        page.wait_for_url("**/#/jobs/*")
        queued = page.inner_text("#job-status")
        page.click("#cancel")
        seen = _statuses_until(web, lambda s: s == "cancelled", timeout_s=20)
        assert (asked, queued, seen[-1]) == (
            "This server needs an API key (top right).",
            "queued",
            "cancelled",
        )
        assert _clean(web) == ([], [])
        next(watched, None)
    finally:
        server.stop()


def test_the_api_docs_load_offline_from_vendored_files(web: Watched, server: Service) -> None:
    """/docs: Swagger UI from this origin only, under the app's policy, lists the API's
    operations (POST /v1/jobs among them) with no error logged."""
    page = web.page
    page.goto(f"{server.url}/docs")
    count = web.wait("document.querySelectorAll('.opblock').length")
    paths = web.js("[...document.querySelectorAll('.opblock-summary-path')].map(e => e.innerText)")
    web.shot("docs")
    assert count >= 10 and "/v1/jobs" in paths
    assert _clean(web) == ([], [])


def test_the_api_reference_loads_offline_from_vendored_files(web: Watched, server: Service) -> None:
    """/redoc: ReDoc from this origin only, under the app's policy, renders every path of
    the OpenAPI (POST /v1/jobs among them) with no error logged."""
    page = web.page
    page.goto(f"{server.url}/redoc")
    web.wait("document.querySelectorAll('[data-section-id^=\"operation/\"]').length > 10")
    with urllib.request.urlopen(f"{server.url}/openapi.json") as answer:
        spec = json.load(answer)
    operations = sum(len(methods) for methods in spec["paths"].values())
    shown = web.js("document.querySelectorAll('[data-section-id^=\"operation/\"]').length")
    titles = web.js("document.body.innerText")
    web.shot("redoc")
    assert shown == operations
    assert "/v1/jobs" in titles
    assert _clean(web) == ([], [])


def _grid_share(web: Watched) -> float:
    """The share of the preview's lower half drawn darker than its background (the floor
    grid's lines: nothing else is drawn there in a new task)."""
    from PIL import Image

    png = web.page.locator("#preview canvas").screenshot()
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    lower = image[image.shape[0] // 2 :]
    background = np.array([0xF4, 0xF6, 0xF8])
    return float(np.mean(np.linalg.norm(lower - background, axis=2) > 12))


def test_the_preview_frames_a_new_task_and_each_new_element_and_shows_the_floor(
    web: Watched, server: Service
) -> None:
    """New: everything drawn is in view, over a floor grid seen in the preview's lower
    half; a box added and then moved 2 m away is framed again at that first edit; after
    zooming out, Fit view frames it all again."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    page.click("#new-task")
    fresh = web.wait("window.armsynth.designer.framed() === 1 && window.armsynth.designer.framed()")
    grid = _grid_share(web)
    page.click("[data-add-obstacle='box']")
    _fill(web, "obstacles.0.pose.xyz.0", 2.0)
    moved = web.wait("window.armsynth.designer.framed() === 1 && window.armsynth.designer.framed()")
    for _ in range(12):
        page.mouse.move(*_centre(page, "#preview"))
        page.mouse.wheel(0, -800)  # zoom in, far past what is drawn
    time.sleep(0.3)
    zoomed = web.js("window.armsynth.designer.framed()")
    page.click("#fit-view")
    fitted = web.wait(
        "window.armsynth.designer.framed() === 1 && window.armsynth.designer.framed()"
    )
    web.shot("designer-framed")
    assert (fresh, moved, fitted) == (1, 1, 1) and zoomed < 1
    assert grid > 0.02
    assert _clean(web) == ([], [])


def _centre(page: Page, selector: str) -> tuple[float, float]:
    box = page.locator(selector).bounding_box()
    assert box is not None
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def test_the_servers_own_problem_shows_beside_its_input_and_holds_the_submission(
    web: Watched, server: Service
) -> None:
    """A time limit the browser's check lets through but the server refuses (above its
    limit): POST /v1/tasks/validate's problem is shown beside the time limit and the
    submit button is disabled; a clearance typed in goes into the task."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    _fill(web, "clearance_m", 0.02)
    web.wait("window.armsynth.designer.settled()")
    task = web.js("window.armsynth.designer.task()")
    _fill(web, "options.time_limit", 1_000_000)
    beside = web.wait(
        "window.armsynth.designer.settled() && "
        "document.querySelector(\"[data-field='options.time_limit'] .error\").textContent"
    )
    blocked = page.is_disabled("#submit")
    web.shot("designer-server-error")
    _fill(web, "options.time_limit", 30)
    web.wait("window.armsynth.designer.settled()")
    cleared = page.inner_text("[data-field='options.time_limit'] .error")
    errors, foreign = _clean(web)
    assert task["clearance_m"] == 0.02
    assert beside == "Input should be less than or equal to 86400"  # the server's words
    assert blocked and cleared == ""
    assert foreign == [] and all("422" in e for e in errors)  # the refused dry runs, logged


def test_the_designer_shows_the_base_region_and_edits_it(web: Watched, server: Service) -> None:
    """Turning the base region on puts it in the task and draws its box; its size and
    yaw typed in change both the task and the drawing; a yaw range backwards is refused
    beside the region (the server's words) and holds the submission; turning it off
    takes it out of the task and the drawing."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    page.check("[data-path='base.region']")
    web.wait("window.armsynth.designer.region() !== null")
    first = web.js("window.armsynth.designer.task().base.region")
    _fill(web, "base.region.size_m.0", 0.6)
    _fill(web, "base.region.yaw_rad.1", 0.5)
    _fill(web, "base.region.step_m", 0.05)
    drawn = web.wait(
        "(r => r.yaw_rad && r.size_m[0] === 0.6 && r)(window.armsynth.designer.region())"
    )
    task = web.js("window.armsynth.designer.task()")
    web.shot("designer-base-region")
    _fill(web, "base.region.yaw_rad.0", 1.0)
    beside = web.wait(
        "window.armsynth.designer.settled() && "
        "document.querySelector(\"[data-field='base.region'] .error\").textContent"
    )
    blocked = page.is_disabled("#submit")
    page.uncheck("[data-path='base.region']")
    web.wait("window.armsynth.designer.region() === null && window.armsynth.designer.settled()")
    after = web.js("window.armsynth.designer.task().base")
    assert first == {"size_m": [0.4, 0.4, 0], "yaw_rad": [0, 0]}
    assert drawn == {"size_m": [0.6, 0.4, 0], "yaw_rad": [0, 0.5]}
    assert task["base"]["region"] == {"size_m": [0.6, 0.4, 0], "yaw_rad": [0, 0.5], "step_m": 0.05}
    assert beside == "yaw_rad is [least, most]: 1.0 > 0.5" and blocked
    assert "region" not in after


def test_a_job_whose_base_the_search_placed_says_where_on_its_page(
    web: Watched, server: Service, tiny: Catalog
) -> None:
    """A job on ``tiny`` whose frames are done only from its base region's edge: its page
    says where the search stood the base, in the result's words, and draws the region."""
    region = {"size_m": [0.6, 0.6, 0.0], "step_m": 0.1}
    task = task_json("tip", tiny_3r_frames(tiny), base={"xyz": [0.3, 0.0, 0.0], "region": region})
    _job_page_done(web, server, task, "tiny")
    page = web.page
    said = page.inner_text("#base-placement", timeout=60_000)
    drawn = web.wait("window.armsynth.viewer && window.armsynth.viewer.region()")
    web.shot("job-base-placed")
    assert said == (
        "Placed by the search: the base stands at (0, 0, 0) m, yaw 0 rad: (-0.3, 0, 0) m "
        "from its region's centre."
    )
    assert drawn == {"size_m": [0.6, 0.6, 0], "yaw_rad": None}
    assert _clean(web) == ([], [])


def test_the_designer_says_the_cycle_reach_goals_dwell_order_home_and_a_load(
    web: Watched, server: Service
) -> None:
    """Two reach goals added, a dwell on the first, a push on the second, order any and a
    home pose: the task has them all (each goal one frame), and the server takes it."""
    page = web.page
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("#submit:not([disabled])")
    page.click("[data-add='goal']")
    page.click("[data-add='goal']")
    _fill(web, "trajectories.1.at.1", 0.1)
    _fill(web, "trajectories.1.dwell_s", 1.5)
    page.check("[data-path='trajectories.2.wrench']")
    _fill(web, "trajectories.2.wrench.force_n.2", 40)
    page.select_option("[data-path='order']", "any")
    page.select_option("[data-path='home.mode']", "pose")
    _fill(web, "home.pose.xyz.2", 0.35)
    web.wait(
        "window.armsynth.designer.settled() && window.armsynth.designer.errors().length === 0"
        " && window.armsynth.designer.serverErrors().length === 0"
    )
    task = web.js("window.armsynth.designer.task()")
    web.shot("designer-cycle")
    goals = task["trajectories"][1:]
    assert [len(t["frames"]) for t in goals] == [1, 1]
    assert goals[0]["frames"][0]["xyz"] == [0.3, 0.1, 0.15] and goals[0]["dwell_s"] == 1.5
    assert goals[1]["wrench"] == {"force_n": [0, 0, 40], "torque_nm": [0, 0, 0], "frame": "tcp"}
    assert task["order"] == "any"
    assert task["home"]["pose"]["xyz"] == [0.25, 0, 0.35]
    assert _clean(web)[1] == []


def test_a_cycle_job_s_page_lists_its_segments_and_plays_the_whole_cycle(
    web: Watched, server: Service, tiny: Catalog
) -> None:
    """A job of two reach goals with a dwell on tiny: its page lists the cycle's
    segments in order, and the viewer's timeline is the whole cycle."""
    design = Design.of(["tbase", "J1", "rod-200", "tip"])
    fa, fb = fk_frames(design, tiny, [np.array([-1.0]), np.array([1.0])])
    task = {
        "end_effector": "tip",
        "trajectories": [
            {"name": "a", "frames": [fa], "dwell_s": 1.0},
            {"name": "b", "frames": [fb]},
        ],
    }
    job = _job_page_done(web, server, task, "tiny")
    page = web.page
    page.wait_for_selector("#cycle-segments", timeout=60_000)
    rows = page.eval_on_selector_all(
        "#cycle-segments tbody tr", "rows => rows.map(r => r.children[0].textContent)"
    )
    played = web.wait("window.armsynth.viewer && window.armsynth.viewer.duration")
    with urllib.request.urlopen(f"{server.url}/v1/jobs/{job['id']}", timeout=30) as r:
        cycle = json.loads(r.read())["result"]["motion"]["cycle_time_s"]
    web.shot("job-cycle")
    assert rows == ["a", "dwell:a", "transition:a->b", "b"]
    assert played == pytest.approx(cycle, abs=0.02)
    assert _clean(web) == ([], [])


def test_a_pushed_catalog_is_listed_and_picked_in_the_designer(
    web: Watched, server: Service, tmp_path: Path
) -> None:
    """A catalog pushed with `armsynth catalog push`: the catalog page lists it as
    yours with its version and parts, and the designer offers it, with its torch among
    the end effectors."""
    from core.model.catalog import content_version
    from tests.helpers import armsynth
    from tests.test_tenant_catalogs import acme_catalog

    root = acme_catalog(tmp_path / "acme")
    assert armsynth("catalog", "push", str(root), "--url", server.url).returncode == 0
    page = web.page
    page.goto(f"{server.url}/#/catalog")
    page.wait_for_selector("#parts tbody tr")
    page.select_option("#catalog-select", "acme-cell")
    page.wait_for_selector("tr[data-part='acme-torch']")
    about = page.inner_text("main p.muted")
    web.shot("catalog-yours")
    page.goto(f"{server.url}/#/designer")
    page.wait_for_selector("select[data-path='catalog']")
    page.select_option("select[data-path='catalog']", "acme-cell")
    page.wait_for_selector(
        "select[data-path='end_effector'] option[value='acme-torch']", state="attached"
    )
    label = page.inner_text("select[data-path='catalog'] option[value='acme-cell']")
    assert f"yours, version {content_version(root)} of 1" in about
    assert label == "acme-cell (yours)"
    assert _clean(web) == ([], [])
