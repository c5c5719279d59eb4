"""The screenshots of docs/play.md: ``cuelearn play`` in Debian's Chromium, a desktop
window (1280x800) and a phone (390x844), mid-frame with spin on the dial, and nine-ball
with the person's ball in hand after the AI's foul (1280x800).

    PYTHONPATH=src python docs/img/play_screenshots.py   # writes docs/img/play_desktop.png, play_phone.png,
                                                         # play_nine_ball.png
"""

import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from play_helpers import PlayServer  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

OUT = Path(__file__).parent
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]


def small(path):
    from PIL import Image

    Image.open(path).convert("RGB").quantize(96).save(path, optimize=True)  # small PNGs for the docs


def nine_ball(page, path):
    """A nine-ball frame from seed 3: the person's break taps at nothing (a foul), the random player
    fouls with ball in hand, and the person drags the white to a free spot and aims at the 1."""
    page.wait_for_function("['idle', 'over'].includes(document.body.dataset.state)", timeout=120_000)
    page.evaluate("localStorage.setItem('cuelearn.player', 'nineballer'); localStorage.setItem('cuelearn.game', "
                  "'nine-ball'); localStorage.setItem('cuelearn.opponent', 'random'); "
                  "localStorage.setItem('cuelearn.speed', '4')")
    page.goto(page.url.split("?")[0] + "?seed=3")
    page.wait_for_function("window.cuelearnDebug.state() && window.cuelearnDebug.state().rules === 'nine-ball' && "
                           "document.body.dataset.state === 'idle'", timeout=120_000)
    page.fill("#angle", f"{-math.pi / 2:.5f}")
    page.eval_on_selector("#power", "el => { el.value = '0.05'; el.dispatchEvent(new Event('input')); }")
    page.keyboard.press("Enter")
    page.wait_for_function("window.cuelearnDebug.state().turn === 'human' && window.cuelearnDebug.state().shots > 1 "
                           "&& document.body.dataset.state === 'idle'", timeout=120_000)
    geo = page.evaluate("window.cuelearnDebug.geometry()")
    box = page.locator("#table").bounding_box()

    def screen(x, y):
        return (box["x"] + (geo["u0"] + y * geo["scale"]) * box["width"] / geo["image_width"],
                box["y"] + (geo["v0"] + x * geo["scale"]) * box["height"] / geo["image_height"])

    wx, wy = page.evaluate("window.cuelearnDebug.white()")
    page.mouse.move(*screen(wx, wy))
    page.mouse.down()
    page.mouse.move(*screen(0.35, 1.1), steps=6)
    page.mouse.up()
    one = page.evaluate("window.cuelearnDebug.state().balls['1']")
    page.fill("#angle", f"{math.atan2(one[1] - 1.1, one[0] - 0.35):.5f}")
    page.dispatch_event("#angle", "input")
    page.screenshot(path=str(path))
    small(path)


def shoot(page, name, viewport, path):
    page.wait_for_function("['idle', 'over'].includes(document.body.dataset.state)", timeout=120_000)
    page.fill("#player-name", name)
    page.select_option("#opponent", "random")
    page.click("#new-game")
    page.wait_for_function("document.getElementById('ai-name').textContent === 'random' && "
                           "document.body.dataset.state === 'idle'", timeout=120_000)
    page.fill("#angle", f"{math.radians(88.6):.5f}")
    page.dispatch_event("#angle", "input")
    box = page.locator("#spin").bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.62, box["y"] + box["height"] * 0.8)  # a touch of draw and side
    page.eval_on_selector("#power", "el => { el.value = '0.6'; el.dispatchEvent(new Event('input')); }")
    page.screenshot(path=str(path))
    small(path)


with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
    srv = PlayServer(Path(tmp) / "data")
    try:
        b = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        for name, vp in (("desktop", {"width": 1280, "height": 800}), ("phone", {"width": 390, "height": 844})):
            page = b.new_page(viewport=vp, device_scale_factor=1, is_mobile=name == "phone", has_touch=name == "phone")
            page.goto(srv.url + "/?seed=1")
            shoot(page, name, vp, OUT / f"play_{name}.png")
            page.close()
        page = b.new_page(viewport={"width": 1280, "height": 800}, device_scale_factor=1)
        page.goto(srv.url + "/")
        nine_ball(page, OUT / "play_nine_ball.png")
        page.close()
        b.close()
    finally:
        srv.stop()
