"""The ``cuelearn simulate`` JSON-lines contract, through a real subprocess."""

import json
import subprocess
import sys

import pytest

GOOD = {"id": "s1", "table": "pool-7ft",
        "models": {"ball_ball": "frictionless-elastic", "cushion": "han-2005"},
        "balls": {"cue": {"x": 0.5, "y": 0.4, "vx": 0.0, "vy": 0.0, "wx": 0, "wy": 0, "wz": 0},
                  "1": {"x": 0.5, "y": 1.5}},
        "strike": {"ball": "cue", "V0": 2.0, "phi": 90.0, "theta": 0.0, "a": 0.0, "b": 0.0}}


def _run(lines, *args):
    text = "".join(line + "\n" for line in lines)
    proc = subprocess.run([sys.executable, "-m", "cuelearn.cli.main", "simulate", *args], input=text,
                          capture_output=True, text=True, timeout=300)
    return proc.returncode, [json.loads(l) for l in proc.stdout.splitlines()], proc.stderr


def test_a_good_line_gives_the_contract_fields():
    rc, out, err = _run([json.dumps(GOOD)])
    assert rc == 0, err
    (line,) = out
    assert line["id"] == "s1"
    assert set(line) == {"id", "balls", "events", "duration", "first_hit", "cushion_hits", "truncated"}
    assert set(line["balls"]) == {"cue", "1"}
    assert set(line["balls"]["cue"]) == {"x", "y", "pocket"}
    assert line["first_hit"] == "1" and line["truncated"] is False
    assert line["events"] > 0 and line["duration"] > 0


BAD = [
    ("not json", "not valid JSON"),
    (json.dumps({**GOOD, "id": "t", "table": "pool-99ft"}), "unknown table"),
    (json.dumps({**GOOD, "id": "m", "models": {"ball_ball": "magic"}}), "unknown ball-ball model"),
    (json.dumps({**GOOD, "id": "b", "strike": {**GOOD["strike"], "ball": "ghost"}}), "not one of the balls"),
    ('{"id": "n", "balls": {"cue": {"x": 0.5, "y": 0.4}}, "strike": {"ball": "cue", "V0": NaN, "phi": 1}}', "finite"),
    ('{"id": "i", "balls": {"cue": {"x": 0.5, "y": Infinity}}}', "finite"),
    (json.dumps({**GOOD, "id": "o", "balls": {"cue": {"x": 2.0, "y": 0.4}}}), "off the cloth"),
    (json.dumps({**GOOD, "id": "v", "balls": {"cue": {"x": 0.5, "y": 0.4}, "1": {"x": 0.52, "y": 0.41}}}), "overlap"),
]


@pytest.mark.parametrize("workers", [[], ["--workers", "2"]])
def test_bad_lines_get_an_error_on_their_line_and_the_rest_still_run(workers):
    lines = [json.dumps(GOOD)] + [b for b, _ in BAD] + [json.dumps({**GOOD, "id": "last"})]
    rc, out, err = _run(lines, *workers)
    assert rc == 1
    assert len(out) == len(lines)
    assert out[0]["id"] == "s1" and "error" not in out[0]
    assert out[-1]["id"] == "last" and "error" not in out[-1]
    for got, (_, needle) in zip(out[1:-1], BAD):
        assert needle in got["error"], got
        assert "\n" not in got["error"]
    assert "Traceback" not in err


def test_workers_give_the_same_answers_as_serial(data_dir):
    lines = (data_dir / "diff_scenarios.jsonl").read_text().splitlines()[:40]
    rc1, serial, _ = _run(lines)
    rc2, batched, _ = _run(lines, "--workers", "2")
    assert rc1 == rc2 == 0
    assert serial == batched
