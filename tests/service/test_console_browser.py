"""The operator console in headless Chromium against a real ``tcfpp serve``.

Debian's ``chromium`` (``/usr/bin/chromium``, or ``TCFPP_CHROMIUM``) is driven by
Playwright with that executable; ``./dev test`` installs it when missing. Every request to
a host other than the service is aborted and recorded, so the console must work offline.
The expected answers come from the API itself (called with httpx), not from the page.

The screenshot is saved to ``tests/artifacts/console.png`` (and the stored-map one to
``console-stored-map.png``; ``docs/img/console.png`` is a
copy of it).
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import httpx
import pytest
from service_helpers import ROOT, TEST_TIMINGS, free_port, start_serve, stop_serve

pytestmark = pytest.mark.service

ARTIFACTS = ROOT / "tests" / "artifacts"


def _chromium() -> str:
    exe = os.environ.get("TCFPP_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(exe).exists():
        pytest.fail("the browser test needs Debian's chromium (./dev test installs it)")
    return exe


def _serve(tmp: Path, **extra_env: str) -> Iterator[str]:
    """The base URL of a ``tcfpp serve`` in embedded mode (its own Redis and worker)."""
    port, log = free_port(), tmp / "serve.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("TCFPP_")}
    env.update(TEST_TIMINGS, TCFPP_DATA_DIR=str(tmp / "data"), TCFPP_PORT=str(port))
    env.update(extra_env)
    proc = start_serve(env, port, log, ready="/readyz", timeout_s=120)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        stop_serve(proc, 60)


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``tcfpp serve`` without API keys."""
    yield from _serve(tmp_path_factory.mktemp("console"))


KEY = "console-test-key"


@pytest.fixture(scope="module")
def keyed_service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``tcfpp serve`` with one API key."""
    yield from _serve(tmp_path_factory.mktemp("console-keyed"), TCFPP_API_KEYS=KEY)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=_chromium(), headless=True, args=["--no-sandbox"])
        yield b
        b.close()


def _offline_page(browser: Any, service: str) -> Iterator[tuple[Any, list[str]]]:
    """A page that may reach only the service; ``blocked`` lists every other URL asked for."""
    allowed = urlsplit(service).netloc
    blocked: list[str] = []
    context = browser.new_context(viewport={"width": 1400, "height": 1000})

    def route(r: Any) -> None:
        url = r.request.url
        if urlsplit(url).netloc == allowed:
            r.continue_()
        else:
            blocked.append(url)
            r.abort()

    context.route("**/*", route)
    context.set_default_timeout(60_000)  # a loaded 2-core machine runs the service too
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    yield page, blocked
    context.close()
    assert not errors, f"JavaScript errors: {errors}"


@pytest.fixture
def offline_page(browser: Any, service: str) -> Iterator[tuple[Any, list[str]]]:
    yield from _offline_page(browser, service)


@pytest.fixture
def keyed_page(browser: Any, keyed_service: str) -> Iterator[tuple[Any, list[str]]]:
    yield from _offline_page(browser, keyed_service)


def _click_world(page: Any, x: float, y: float) -> None:
    """Click the map at world point ``(x, y)`` [m]."""
    sx, sy = page.evaluate(
        """([x, y]) => {
            const m = document.querySelector('#world').getScreenCTM();
            return [m.a * x + m.c * y + m.e, m.b * x + m.d * y + m.f];
        }""",
        [x, y],
    )
    page.mouse.click(sx, sy)


def _banner(page: Any) -> str:
    return str(page.locator("#feasibility").inner_text())


def _wait_planned(page: Any, previous: str) -> str:
    page.wait_for_function(
        """(prev) => {
            const b = document.querySelector('#feasibility');
            return b.dataset.state !== 'planning' && b.textContent !== prev;
        }""",
        arg=previous,
        timeout=60_000,
    )
    return _banner(page)


def _wait_result(page: Any) -> None:
    """The job's stream delivered its last event (the job with its result)."""
    page.wait_for_function(
        "document.querySelector('#job-progress').textContent.startsWith('succeeded')",
        timeout=300_000,
    )
    # The state event says "succeeded" just before the result event arrives.
    page.wait_for_function("window.tcfppConsole.sseLog.at(-1)?.[0] === 'result'")


def _wait_submitted(page: Any) -> None:
    """The job was accepted (else the server's refusal is the failure)."""
    page.wait_for_function(
        "window.tcfppConsole.job !== null || document.querySelector('#error').textContent"
    )
    assert page.locator("#error").inner_text() == ""


STEPS = 4000
"""The console's job: small, yet long enough for progress reports before its end."""


def test_console_plans_replans_trains_and_streams_progress(
    offline_page: tuple[Any, list[str]], service: str
) -> None:
    page, blocked = offline_page
    api = httpx.Client(base_url=service, timeout=60)
    first = api.get("/v1/maps").json()[0]["name"]
    problem = api.get(f"/v1/maps/{first}").json()
    ref = api.post("/v1/reference-paths", json=problem).json()
    assert ref["feasible"]

    page.goto(service + "/")
    page.wait_for_function(
        "document.querySelector('#feasibility').dataset.state === 'feasible'", timeout=60_000
    )
    # The bundled map's reference path is drawn: the server's points, with real extent.
    assert page.locator("#map-select").input_value() == first
    drawn = page.locator("#ref-path").get_attribute("points").split()
    assert len(drawn) == len(ref["reference_path"])
    for got, want in zip(drawn, ref["reference_path"], strict=True):
        x, y = map(float, got.split(","))
        assert (x, y) == pytest.approx(tuple(want), abs=1e-9)
    box = page.evaluate(
        "(() => { const b = document.querySelector('#ref-path').getBBox();"
        " return [b.width, b.height]; })()"
    )
    assert box[0] > 1.0
    assert f"{ref['length']:.2f} m" in _banner(page)
    # ... and so is the guide (the same class drawn with room to spare).
    guide = page.locator("#guide-path").get_attribute("points").split()
    assert len(guide) == len(ref["guide"]["poses"]) >= 2
    assert page.locator("#candidate-table tbody tr").count() == len(ref["candidates"])

    # Change the goal by clicking the map: the message follows the server's new answer.
    before = _banner(page)
    page.check("input[name=tool][value=goal]")
    w, h = problem["map"]["width"], problem["map"]["height"]
    _click_world(page, 0.9 * w, 0.9 * h)
    after = _wait_planned(page, before)
    goal = page.evaluate("window.tcfppConsole.problem.goal")
    moved = {**problem, "goal": {**problem["goal"], "x": goal["x"], "y": goal["y"]}}
    want = api.post("/v1/reference-paths", json=moved).json()
    assert want["feasible"] and want["length"] != pytest.approx(ref["length"])
    assert after.startswith("Feasible") and f"{want['length']:.2f} m" in after

    # A cable too short for the new goal: the console says so and asks to redefine it.
    page.fill("#cable-length", "4")
    short = _wait_planned(page, after)
    short_cable = {**moved, "cable": {**moved["cable"], "length": 4.0}}
    want = api.post("/v1/reference-paths", json=short_cable).json()
    assert not want["feasible"]
    assert short == want["message"] and "redefine the goal" in short.lower()
    assert page.locator("#feasibility.bad").count() == 1
    page.fill("#cable-length", str(problem["cable"]["length"]))
    _wait_planned(page, short)

    # A small job: its progress arrives over Server-Sent Events, then its result.
    streams: list[Any] = []
    page.on("response", lambda r: streams.append(r) if r.url.endswith("/events") else None)
    # plain DQN (the fast preset may plan before any DQN step, so no step count rises)
    page.select_option("#preset", "table1")
    page.fill("#timesteps", str(STEPS))
    page.fill("#learning-starts", "500")
    page.click("#job-submit")
    _wait_submitted(page)
    _wait_result(page)
    assert streams and streams[0].headers["content-type"].startswith("text/event-stream")
    log = page.evaluate("window.tcfppConsole.sseLog")
    assert log[0][0] == "state" and log[-1] == ["result", "succeeded"], log
    job_id = page.evaluate("window.tcfppConsole.job.id")
    job = api.get(f"/v1/training-jobs/{job_id}").json()
    done = job["progress"]["timesteps"]  # STEPS, or fewer if training stopped early
    assert job["status"] == "succeeded" and 0 < done <= STEPS
    # Progress arrived while the job ran, not only with the end.
    assert any(e == "progress" and 0 < v < done for e, v in log), log
    assert f"steps {done} / {STEPS}" in page.locator("#job-progress").inner_text()

    # The plan beside the reference path and the guide, tracked; playback; the policy.
    page.wait_for_function(
        "document.querySelectorAll('#compare-table tbody tr').length >= 3", timeout=60_000
    )
    planned = page.locator("#compare polyline.planned").get_attribute("points").split()
    assert len(planned) == len(job["result"]["planned_path"])
    assert page.locator("#pb-slider").is_enabled()
    page.wait_for_function(
        f"document.querySelector('#jobs tbody tr[data-id=\"{job_id}\"] a') !== null",
        timeout=60_000,
    )
    with page.expect_download() as dl:
        page.click(f"#jobs tbody tr[data-id='{job_id}'] a")
    assert dl.value.suggested_filename == f"{job['result']['policy_id']}.zip"
    steps = int(page.locator("#pb-slider").get_attribute("max"))
    assert steps > 10
    page.fill("#pb-slider", str(steps // 2))
    page.dispatch_event("#pb-slider", "input")
    assert float(page.locator("#pb-robot").get_attribute("r")) > 0
    assert len(page.locator("#pb-cable").get_attribute("points").split()) >= 2
    assert page.locator("#pb-label").inner_text().startswith("t = ")

    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "console.png"), full_page=True)

    # The next leg from the tracked one's end: its cable becomes the deployed cable.
    final = page.evaluate("window.tcfppConsole.lastTrack")
    before = _banner(page)
    page.click("#cable-previous")
    deployed = page.locator("#deployed-cable").get_attribute("points").split()
    assert len(deployed) == len(final["final_cable"]) + 1
    _wait_planned(page, before)
    assert blocked == [], f"the console asked for other hosts: {blocked}"


def test_docs_render_offline(offline_page: tuple[Any, list[str]], service: str) -> None:
    page, blocked = offline_page
    page.goto(service + "/docs")
    title = page.locator(".swagger-ui .info .title")
    title.wait_for(timeout=60_000)
    assert "TCFPP" in title.inner_text()
    assert page.locator(".swagger-ui .opblock").count() > 10
    assert blocked == [], f"/docs asked for other hosts: {blocked}"
    page.goto(service + "/redoc")
    page.locator(".api-info h1, .api-content h1").first.wait_for()
    assert "TCFPP" in page.locator(".api-content").inner_text()
    # not even for the logo of ReDoc's "API docs by Redocly" badge
    assert page.locator("text=API docs by Redocly").count() == 1
    assert blocked == [], f"/redoc asked for other hosts: {blocked}"


def test_console_with_api_keys_asks_for_one_then_works(
    keyed_page: tuple[Any, list[str]], keyed_service: str
) -> None:
    page, blocked = keyed_page
    page.goto(keyed_service + "/")
    error = page.locator("#error")
    error.wait_for(state="visible", timeout=60_000)
    page.wait_for_function("document.querySelector('#error').textContent.includes('401')")
    assert "API key" in error.inner_text()
    assert page.locator("#feasibility").get_attribute("data-state") is None

    page.fill("#api-key", KEY)
    page.dispatch_event("#api-key", "change")
    page.wait_for_function(
        "document.querySelector('#feasibility').dataset.state === 'feasible'", timeout=60_000
    )
    # The job's event stream needs the key too (fetch, not EventSource).
    page.fill("#timesteps", "600")
    page.fill("#learning-starts", "200")
    page.click("#job-submit")
    _wait_submitted(page)
    _wait_result(page)
    assert page.evaluate("window.tcfppConsole.sseLog").pop() == ["result", "succeeded"]
    job_id = page.evaluate("window.tcfppConsole.job.id")
    row = f"#jobs tbody tr[data-id='{job_id}'] a"
    page.wait_for_selector(row, timeout=60_000)
    with page.expect_download() as dl:
        page.click(row)
    assert Path(dl.value.path()).read_bytes()[:2] == b"PK"  # the policy's zip
    assert page.locator("#error").inner_text() == ""
    assert blocked == []


def test_console_drives_a_mission_leg_and_carries_the_cable(
    offline_page: tuple[Any, list[str]], service: str
) -> None:
    page, blocked = offline_page
    page.goto(service + "/")
    page.wait_for_function("document.querySelector('#feasibility').dataset.state === 'feasible'")
    page.click("#mission-start")
    page.wait_for_function(
        "document.querySelector('#mission-state').textContent.startsWith('mis_')"
    )
    mission_id = page.evaluate("window.tcfppConsole.mission.id")
    page.click("#mission-leg")
    page.wait_for_function("!document.querySelector('#mission-drive').disabled")
    assert "1 leg(s)" in page.locator("#mission-state").inner_text()
    assert page.locator("#feasibility").get_attribute("data-state") == "feasible"
    page.click("#mission-drive")
    page.wait_for_function("document.querySelector('#mission-drive').disabled")

    mission = httpx.get(f"{service}/v1/missions/{mission_id}", timeout=30).json()
    st = mission["state"]
    assert mission["open_leg"] is None and len(mission["legs"]) == 1
    # The drawn cable is the server's cable after the leg; the next leg starts at its pose.
    deployed = page.locator("#deployed-cable").get_attribute("points").split()
    assert len(deployed) == len(st["cable"]["nodes"]) + 1
    start = page.evaluate("window.tcfppConsole.problem.start")
    assert (start["x"], start["y"]) == pytest.approx(tuple(st["pose"][:2]))
    assert st["cable"]["h_signature"], "the leg past the obstacles leaves the cable wound"
    cls = ", ".join(str(k) for k in st["cable"]["h_signature"])
    assert f"cable class [{cls}]" in page.locator("#mission-state").inner_text()
    assert blocked == []


def test_console_plans_on_a_stored_slam_map_in_its_own_frame(
    offline_page: tuple[Any, list[str]], service: str
) -> None:
    """A SLAM map (the TurtleBot3 sandbox) stored with its origin moved to (3, -2) and
    turned by 0.6 rad: the console lists it, draws its grid placed by that origin, takes
    the clicked start, goal and base in the map frame, and draws the server's answer."""
    page, blocked = offline_page
    data = ROOT / "tests" / "data" / "maps"
    yaml = (data / "tb3_sandbox.yaml").read_text()
    turned = yaml.replace("origin: [-10.000000, -10.000000, 0.000000]", "origin: [3.0, -2.0, 0.6]")
    assert turned != yaml
    api = httpx.Client(base_url=service, timeout=60)
    files = {
        "yaml": ("turned.yaml", turned),
        "image": ("tb3_sandbox.pgm", (data / "tb3_sandbox.pgm").read_bytes()),
    }
    r = api.post("/v1/maps", files=files, params={"name": "turned sandbox"})
    assert r.status_code in (200, 201), r.text
    map_id = r.json()["id"]
    c, s = math.cos(0.6), math.sin(0.6)

    def turn(x: float, y: float) -> tuple[float, float]:
        gx, gy = x + 10.0, y + 10.0  # the plain sandbox's map frame -> its grid
        return (3.0 + c * gx - s * gy, -2.0 + s * gx + c * gy)

    page.goto(service + "/")
    page.wait_for_function("document.querySelector('#feasibility').dataset.state !== undefined")
    page.wait_for_function(
        f"[...document.querySelectorAll('#map-select option')].some(o => o.value === '{map_id}')"
    )
    assert "stored map" in page.locator(f"#map-select option[value='{map_id}']").inner_text()
    page.select_option("#map-select", map_id)
    page.wait_for_function("window.tcfppConsole.problem.map.frame !== undefined")
    # the grid (obstacles, background) is placed in the map frame by the origin
    m = page.evaluate(
        """() => {
            const w = document.querySelector('#world').getCTM().inverse();
            const g = w.multiply(document.querySelector('#grid').getCTM());
            return [g.a, g.b, g.c, g.d, g.e, g.f];
        }"""
    )
    assert m == pytest.approx([c, s, -s, c, 3.0, -2.0], abs=1e-6)
    # the view fits the free space's outer wall (a few metres), not the 20 m grid
    view_w = float(page.locator("#map").get_attribute("viewBox").split()[2])
    assert 2.0 < view_w < 8.0, view_w

    for tool, (x, y) in (("goal", (0.55, 0.55)), ("base", (-1.6, -1.6)), ("start", (-1.6, -0.55))):
        seq = page.evaluate("window.tcfppConsole.planSeq")
        page.check(f"input[name=tool][value={tool}]")
        _click_world(page, *turn(x, y))
        # this edit's plan has run (a plan between edits may fail: the robot still sits
        # where the first problem put it)
        page.wait_for_function(
            """(seq) => window.tcfppConsole.planSeq > seq
                && document.querySelector('#feasibility').dataset.state !== 'planning'""",
            arg=seq,
        )
    problem = page.evaluate("window.tcfppConsole.problem")
    goal = (problem["goal"]["x"], problem["goal"]["y"])
    assert goal == pytest.approx(turn(0.55, 0.55), abs=0.05)  # a click is a few cm wide
    assert page.locator("#feasibility").get_attribute("data-state") == "feasible", _banner(page)
    ref = api.post("/v1/reference-paths", json=problem).json()
    assert ref["feasible"] and ref["frame_id"] == "map"
    drawn = page.locator("#ref-path").get_attribute("points").split()
    assert len(drawn) == len(ref["reference_path"])
    for got, want in zip(drawn, ref["reference_path"], strict=True):
        assert tuple(map(float, got.split(","))) == pytest.approx(tuple(want), abs=1e-9)
    assert math.dist(ref["reference_path"][-1], goal) < 1e-6  # in the map frame
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "console-stored-map.png"), full_page=True)
    assert blocked == []
