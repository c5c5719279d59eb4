"""Tests for ``cuelearn render`` and ``cuelearn shot`` (run as subprocesses, as a user would)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from cuelearn.game import Layout

L = 1.9812


# the console script's entry (cuelearn.cli.main:main); not "python -m cuelearn.cli.main", which runs the
# dispatcher as __main__ with a second copy of UserError that the subcommands' errors are not instances of
_MAIN = "import sys; from cuelearn.cli.main import main; sys.exit(main(sys.argv[1:]))"


def cli(*args, timeout=180):
    return subprocess.run([sys.executable, "-c", _MAIN, *args], capture_output=True, text=True, timeout=timeout)


def assert_user_error(out, words):
    assert out.returncode == 2, out
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], out.stderr


def test_render_png(tmp_path):
    p = tmp_path / "t.png"
    out = cli("render", "--layout", "random", "--seed", "3", "--width", "640", "--out", str(p))
    assert out.returncode == 0, out.stderr
    im = Image.open(p)
    assert im.size == (640, 320)
    a = np.asarray(im)
    assert np.any(np.all(a == (245, 245, 245), axis=-1))  # the white is there


def test_render_paper_view_and_file_layout(tmp_path):
    lay = tmp_path / "lay.json"
    Layout("pool-9ft", {"white": (0.6, 0.6), "r2": (0.6, 1.9)}).save(lay)
    p = tmp_path / "t.png"
    out = cli("render", "--layout", str(lay), "--paper", "--out", str(p))
    assert out.returncode == 0, out.stderr
    assert "pool-9ft" in out.stdout and Image.open(p).size == (256, 128)


@pytest.mark.parametrize("content, words", [
    ("{oops", "not valid JSON"),
    ('{"balls": {"white": {"x": 0.5, "y": 0.5}, "r1": {"x": 0.51, "y": 0.5}}}', "overlap"),
    ('{"balls": {"white": {"x": 0.5, "y": 0.5}, "r99": {"x": 0.5, "y": 1.5}}}', "unknown ball id"),
    ('{"balls": {"white": {"x": 5.0, "y": 0.5}, "r1": {"x": 0.5, "y": 1.5}}}', "off the cloth"),
])
def test_render_bad_layout_file(tmp_path, content, words):
    f = tmp_path / "bad.json"
    f.write_text(content)
    assert_user_error(cli("render", "--layout", str(f), "--out", str(tmp_path / "x.png")), words)


def test_render_bad_arguments(tmp_path):
    assert_user_error(cli("render", "--table", "pool-8ft", "--out", str(tmp_path / "x.png")), "unknown table")
    assert_user_error(cli("render", "--out", str(tmp_path / "x.jpg")), ".png")
    assert_user_error(cli("render", "--out", str(tmp_path / "no" / "x.png")), "does not exist")
    assert_user_error(cli("render", "--layout", str(tmp_path / "missing.json"), "--out", str(tmp_path / "x.png")),
                      "cannot read")


def test_shot_json_red_and_white_together(tmp_path):
    lay = tmp_path / "lay.json"
    Layout("pool-7ft", {"white": (0.4, L / 2), "r1": (0.0296, L / 2), "r2": (0.5, 1.7)}).save(lay)
    out = cli("shot", "--power", "0.3", "--angle", str(math.pi), "--layout", str(lay), "--json")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 1
    d = json.loads(lines[0])
    assert d["reward"] == 2.0 and d["potted"] == ["r1"] and d["white_potted"] is True and d["first_hit"] == "r1"
    assert set(d["balls"]) == {"white", "r1", "r2"}  # reds left out of the layout are not listed
    assert d["balls"]["r1"]["pocket"] == "lc" and d["balls"]["r2"]["pocket"] is None
    assert d["respotted"]["white"] == {"x": 0.4, "y": L / 2}


def test_shot_text_and_gif(tmp_path):
    gif = tmp_path / "s.gif"
    out = cli("shot", "--power", "0.3", "--angle", "1.5708", "--gif", str(gif), "--width", "128")
    assert out.returncode == 0, out.stderr
    assert "first hit: r1" in out.stdout and "reward: +0.5" in out.stdout
    assert Image.open(gif).n_frames > 10


def test_shot_bad_input(tmp_path):
    assert_user_error(cli("shot", "--power", "1.5", "--angle", "0"), "--power")
    assert_user_error(cli("shot", "--power", "nan", "--angle", "0"), "--power")
    assert_user_error(cli("shot", "--power", "0.5", "--angle", "inf"), "--angle")
    assert_user_error(cli("shot", "--power", "0.5", "--angle", "0", "--a", "0.9", "--b", "0.9"), "inside the ball")
    assert_user_error(cli("shot", "--power", "0.5", "--angle", "0", "--gif", str(tmp_path / "x.png")), ".gif")
    f = tmp_path / "bad.json"
    f.write_text('{"balls": {"white": {"x": 0.5, "y": 0.5}}}')
    assert_user_error(cli("shot", "--power", "0.5", "--angle", "0", "--layout", str(f)), "no red")
    # argparse's own errors (missing or non-numeric values) also exit 2 without a traceback
    out = cli("shot", "--power", "abc", "--angle", "0")
    assert out.returncode == 2 and "Traceback" not in out.stderr
