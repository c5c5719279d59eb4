"""``cuelearn play`` in a real browser: Debian's Chromium driven by Playwright.

The test starts ``cuelearn play --no-browser`` on 127.0.0.1 and a free port,
loads the page, aims and shoots through the page's own controls, waits for
the animation and the AI's reply, and checks the scores, the canvas, the
playback rate (requestAnimationFrame timestamps) and that the page logged
no console error. A screenshot is kept in ``tests/artifacts/`` (its path is
printed). Chromium comes from Debian (``apt-get install chromium``, done by
``.ci/run``); without it the test is skipped, saying so.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fastapi")
pytest.importorskip("websockets")
playwright = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")

from play_helpers import PlayServer, train_tiny_learner  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
ARTIFACTS = Path(__file__).parent / "artifacts"

if not Path(CHROMIUM).exists():
    pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium; .ci/run installs it)", allow_module_level=True)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    base = tmp_path_factory.mktemp("browser")
    run = train_tiny_learner(base / "learner")
    srv = PlayServer(base / "data", "--learner", run)
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    # launch() starts Chromium on a fresh temporary profile (--user-data-dir) of its own
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _page(browser, url):
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    problems = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.goto(url)
    return page, problems


def _canvas(page) -> str:
    return page.evaluate("document.getElementById('table').toDataURL('image/png')")


def _wait_ready(page, timeout=60_000):
    page.wait_for_function("['idle', 'over'].includes(document.body.dataset.state)", timeout=timeout)


def _set_power(page, p: float) -> None:
    page.eval_on_selector("#power", "(el, v) => { el.value = String(v); el.dispatchEvent(new Event('input')); }", p)


def test_play_a_shot_in_the_browser(server, browser):
    page, problems = _page(browser, server.url + "/?seed=42")
    try:
        _wait_ready(page)
        specs = page.eval_on_selector_all("#opponent option", "os => os.map(o => o.value)")
        assert specs == [o["spec"] for o in server.get("/api/opponents")["opponents"]]
        page.select_option("#opponent", "expert:rank=1")
        page.click("#new-game")
        page.wait_for_function("document.getElementById('ai-name').textContent === 'expert:rank=1'")
        _wait_ready(page)
        assert page.text_content("#score-human") == "0" and page.text_content("#score-ai") == "0"
        assert page.get_attribute("#turn", "data-turn") == "human"
        assert page.evaluate("window.cuelearnDebug.aim()") is not None  # the aim line ends at a ball
        before = _canvas(page)

        # the break, through the page's controls: into r1 at power 0.3 (+0.5, nothing potted: the AI's visit)
        page.fill("#angle", f"{math.pi / 2:.6f}")
        assert page.evaluate("window.cuelearnDebug.aim()") == "r1"
        _set_power(page, 0.3)
        page.click("#shoot")
        page.wait_for_function("document.body.dataset.state === 'animating'", timeout=30_000)
        _wait_ready(page, timeout=180_000)  # the animation, then the AI's shots, each animated
        assert page.text_content("#score-human") == "0.5"
        assert page.text_content("#score-ai") != "0"  # the expert hits (+0.5, +10 a pot) or fouls (-8)
        stats = page.evaluate("window.cuelearnStats")
        assert stats["shots"] >= 2 and len(stats["animations"]) == stats["shots"]
        assert _canvas(page) != before
        assert page.get_attribute("#turn", "data-turn") in ("human", "over")

        # playback at 60 frames per second: the rAF timestamps of the longest animation
        longest = max(stats["animations"], key=lambda a: a["frames"])
        gaps = np.diff(longest["stamps"])
        assert longest["frames"] > 30 and len(longest["stamps"]) >= 0.8 * longest["frames"]
        assert 12.0 < float(np.median(gaps)) < 25.0, np.median(gaps)
        played = (longest["stamps"][-1] - longest["stamps"][0]) / 1000  # s of playback: the shot's own length
        assert played == pytest.approx((longest["frames"] - 1) / 60, rel=0.15, abs=0.05)

        # replay of the last shot
        n = len(stats["animations"])
        page.click("#replay")
        _wait_ready(page)
        assert page.evaluate("window.cuelearnStats.animations.length") == n + 1
        assert page.evaluate("window.cuelearnStats.animations.at(-1).replay") is True

        # aiming by keys and by dragging on the table
        if page.get_attribute("#turn", "data-turn") == "human":
            a0 = float(page.input_value("#angle"))
            page.focus("#table")
            page.keyboard.press("ArrowLeft")
            assert float(page.input_value("#angle")) == pytest.approx((a0 + math.radians(0.5)) % (2 * math.pi),
                                                                      abs=1e-3)
            box = page.locator("#table").bounding_box()
            geo = page.evaluate("window.cuelearnDebug.geometry()")
            wx, wy = page.evaluate("window.cuelearnDebug.white()")
            page.mouse.move(box["x"] + box["width"] * 0.5, box["y"] + box["height"] * 0.5)
            page.mouse.down()
            mx, my = box["x"] + box["width"] * 0.92, box["y"] + box["height"] * 0.3
            page.mouse.move(mx, my, steps=4)
            page.mouse.up()
            col = (mx - box["x"]) * geo["image_width"] / box["width"]
            row = (my - box["y"]) * geo["image_height"] / box["height"]
            x, y = (row - geo["v0"]) / geo["scale"], (col - geo["u0"]) / geo["scale"]
            want = math.atan2(y - wy, x - wx) % (2 * math.pi)
            assert float(page.input_value("#angle")) == pytest.approx(want, abs=2e-3)

        ARTIFACTS.mkdir(exist_ok=True)
        shot = ARTIFACTS / "play_browser.png"
        page.screenshot(path=str(shot))
        print(f"screenshot: {shot}")
        assert problems == [], problems
    finally:
        page.close()


def test_new_game_and_errors_are_shown_not_logged(server, browser):
    page, problems = _page(browser, server.url + "/")
    try:
        _wait_ready(page)
        page.select_option("#opponent", "random")
        page.click("#new-game")
        page.wait_for_function("document.getElementById('ai-name').textContent === 'random'")
        _wait_ready(page)
        # a bad angle is caught on the page; nothing is sent
        page.fill("#angle", "")
        page.click("#shoot")
        assert "angle" in page.text_content("#message")
        assert problems == [], problems
    finally:
        page.close()
