"""The fast JSON-lines path of ``cuelearn simulate --workers`` (physics.io's
``parse_fast``, ``check_rows``, ``response_lines``) against the
sentence-giving one (``loads`` + ``parse_request``, ``dumps(response(...))``):
whatever the fast path accepts, the strict one accepts with the same numbers;
whatever it writes, the strict one writes character for character."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cuelearn.cli.simulate import parse_line
from cuelearn.physics import BallState, simulate_batch
from cuelearn.physics.io import (check_rows, dumps, parse_fast, parse_request, response, response_lines,
                                 row_from_request)
from cuelearn.physics.table import get_table

ROOT = Path(__file__).resolve().parents[1]
R = 0.028575          # BallParams().R
W, L = 0.9906, 1.9812  # pool-7ft cloth, m

GOOD = {"id": "g", "balls": {"cue": {"x": 0.5, "y": 0.4}, "1": {"x": 0.5, "y": 1.5}},
        "strike": {"ball": "cue", "V0": 2.0, "phi": 90.0}}


def _with(path: tuple, value) -> bytes:
    """GOOD with the key at ``path`` set to ``value`` (``...`` deletes it)."""
    obj = json.loads(json.dumps(GOOD))
    node = obj
    for key in path[:-1]:
        node = node[key]
    if value is ...:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return json.dumps(obj).encode()


def _edge_lines() -> list[bytes]:
    """Lines at and around every bound and rule the strict path checks."""
    lines = []
    for v in (0, 0.0, -0.0, 20, 20.0, 20.000000000000004, -1e-300, 1e-300, 19.999999999999996, True, "2", None,
              [2], 1e400, 10 ** 19, 10 ** 25):
        lines.append(_with(("strike", "V0"), v))
    for v in (360, 360.0, 360.00000000000006, -360.0, -360.00000000000006, 1e308):
        lines.append(_with(("strike", "phi"), v))
    for v in (0, 89.99999999999999, 90, 90.0, -0.0, -1e-320):
        lines.append(_with(("strike", "theta"), v))
    for a, b in ((0.6, 0.8), (0.6, 0.7999999999999999), (1, 0), (0.99999999999, 0), (0.7071067811865476,) * 2):
        obj = json.loads(_with(("strike", "a"), a))
        obj["strike"]["b"] = b
        lines.append(json.dumps(obj).encode())
    for x in (R, R - 1e-17, R + 1e-17, W - R, W - R + 1e-16, 0.0, -0.5, 1, 0):
        lines.append(_with(("balls", "cue", "x"), x))
    for y in (R, L - R, L - R + 1e-15, 1.5 - 2 * R + 1e-9, 1.5 - 2 * R, 1.5 - 2 * R + 2e-9, 1.5 - 2 * R - 1e-12):
        lines.append(_with(("balls", "cue", "y"), y))   # the last ones touch ball "1" at (0.5, 1.5)
    for key, v in (("vx", 30.0), ("vx", 30.000000000000004), ("vy", -30), ("wz", 3000), ("wz", 3000.0000000000005),
                   ("wx", 1e154), ("vx", float("nan")), ("vx", 0.0), ("vx", -0.0), ("wy", 1)):
        lines.append(_with(("balls", "cue", key), v))
    lines += [
        _with(("strike", "ball"), "1"), _with(("strike", "ball"), 1), _with(("strike", "ball"), "ghost"),
        _with(("strike", "ball"), True), _with(("strike", "ball"), ...), _with(("strike", "V0"), ...),
        _with(("strike", "phi"), ...), _with(("strike",), None), _with(("strike",), ...), _with(("strike",), []),
        _with(("strike", "spin"), 1), _with(("balls", "cue", "z"), 1), _with(("balls", "cue", "y"), ...),
        _with(("balls", "cue"), []), _with(("balls", "cue"), {}), _with(("balls",), {}), _with(("balls",), []),
        _with(("id",), 7), _with(("id",), -(2 ** 63 - 1)), _with(("id",), 2 ** 63), _with(("id",), 1.0),
        _with(("id",), True), _with(("id",), None), _with(("id",), "a:b"), _with(("id",), "caf\u00e9 %s %d"),
        _with(("id",), ...), _with(("tags",), ["a", "b"]), _with(("tags",), []), _with(("tags",), ["a", 1]),
        _with(("tags",), "a"), _with(("tags",), None), _with(("table",), "pool-9ft"), _with(("table",), "snooker-12ft"),
        _with(("table",), "pool-99ft"), _with(("table",), None), _with(("table",), 7),
        _with(("models",), {}), _with(("models",), None), _with(("models",), []), _with(("models",), 0),
        _with(("models",), {"ball_ball": "frictional-inelastic"}), _with(("models",), {"cushion": "han-2005"}),
        _with(("models",), {"ball_ball": "magic"}), _with(("models",), {"ball_ball": 1}),
        _with(("models",), {"ball_ball": []}),
        _with(("models",), {"spin": "x"}), _with(("models",), {"ball_ball": "frictionless-elastic",
                                                               "cushion": "han-2005"}),
        _with(("extra",), 1),
        b'{"id": "d", "id": "e", "balls": {"cue": {"x": 0.5, "y": 0.4}}}',
        b'{"id": "d", "balls": {"cue": {"x": 0.5, "y": 0.4, "x": 0.6}}}',
        b'{"id": "d", "balls": {"cue": {"x": 0.5, "y": 0.4}, "cue": {"x": 0.5, "y": 1.0}}}',
        b'{"id": "d", "balls": {"cue": {"x": 0.5, "y": 0.4}}, "strike": {"ball": "cue", "V0": 1, "V0": 2, "phi": 0}}',
        b'{"id": "d:", "balls": {"cue": {"x": 0.5, "y": 0.4}}}',
        b'{"id": "x", "balls": {"cue": {"x": 0.5, "y": 0.4}}}',
        b'{"id": "x", "balls": {"cue": {"x": 0.5, "y": 0.4, "vy": 2.0}, "1": {"x": 0.5, "y": 1.5}}}',
        b'{"id": "x", "balls": {"a": {"x": 0.5, "y": 0.4, "vy": 2.0}, "1": {"x": 0.5, "y": 1.5}}}',
        b'  {"id": "ws", "balls": {"cue": {"x": 0.5, "y": 0.4}}}  \r',
        b'\xef\xbb\xbf{"id": "bom", "balls": {"cue": {"x": 0.5, "y": 0.4}}}',
        b'{"id": "caf\xe9", "balls": {"cue": {"x": 0.5, "y": 0.4}}}',
        b'{"id": "x", "balls": {"cue": {"x": 0.5, "y": 0.4}}} {}',
        b'{"id": "x", "balls": {"cue": {"x": 0.5, "y": 1' + b"0" * 30 + b'}}}',
        b'{"id": "x", "balls": {"cue": {"x": 0.5, "y": 0.4}}, "tags": [' + b"[" * 40 + b"]" * 40 + b"]}",
        b"[" * 1000 + b"]" * 1000, b"not json", b"null", b"[]", b'"x"', b"1",
    ]
    return lines


def _random_lines(rng: random.Random, n: int) -> list[bytes]:
    """Requests with 1-16 balls anywhere near the cloth, moving or not, with
    and without strikes, some made invalid by one random change."""
    out = []
    for k in range(n):
        balls = {}
        for b in range(rng.randrange(1, 17)):
            ball = {"x": rng.uniform(-0.01, W + 0.01), "y": rng.uniform(-0.01, L + 0.01)}
            if rng.random() < 0.2:
                ball.update(vx=rng.uniform(-31, 31), wz=rng.choice([0, rng.uniform(-3100, 3100)]))
            balls["cue" if b == 0 else str(b)] = ball
        req = {"id": rng.choice([f"r{k}", k, None]), "balls": balls}
        if rng.random() < 0.8:
            req["strike"] = {"ball": rng.choice(list(balls)), "V0": rng.uniform(-0.5, 21), "phi": rng.uniform(-370, 370),
                             "theta": rng.choice([0.0, rng.uniform(-1, 91)]), "a": rng.uniform(-0.8, 0.8),
                             "b": rng.uniform(-0.8, 0.8)}
        if rng.random() < 0.3:
            req["models"] = {"ball_ball": rng.choice(["frictional-inelastic", "frictionless-elastic", "bogus"])}
        line = json.dumps(req)
        if rng.random() < 0.2:
            cut = rng.randrange(len(line))
            line = line[:cut] + rng.choice(['"', ":", ",", "}", " 1", "NaN", ""]) + line[cut + 1:]
        out.append(line.encode())
    return out


def _corpus() -> list[bytes]:
    lines = _edge_lines()
    lines += (ROOT / "bench/data/racked_200.jsonl").read_bytes().splitlines()[:50]
    lines += (ROOT / "tests/data/diff_scenarios.jsonl").read_bytes().splitlines()
    lines += _random_lines(random.Random(18), 1500)
    return lines


def _rows_arrays(rows):
    n = len(rows[0].ids)
    xy = np.array([r.xy for r in rows], dtype=np.float64).reshape(len(rows), n, 2)
    moving = np.array([r.motion or [0.0] * 5 * n for r in rows], dtype=np.float64).reshape(len(rows), n, 5)
    strikes = np.array([r.strike or [0.0] * 5 for r in rows], dtype=np.float64).reshape(len(rows), 5)
    return xy, moving, strikes


def test_the_fast_path_accepts_only_what_the_strict_path_accepts_with_the_same_numbers():
    accepted = refused_late = declined = 0
    for k, line in enumerate(_corpus()):
        row = parse_fast(line)
        req, err = parse_line(1, line)
        if row is None:
            declined += 1
            continue
        ok = bool(check_rows(get_table(row.table), *_rows_arrays([row]))[0])
        if err is not None:
            assert not ok, (line, err)   # the strict path refuses: the fast one must not say yes
            refused_late += 1
            continue
        if not ok:
            continue
        accepted += 1
        strict = row_from_request(req)
        assert (row.id, row.table, row.models, row.ids, row.strike_ball) == \
            (strict.id, strict.table, strict.models, strict.ids, strict.strike_ball), line
        for mine, theirs in zip(_rows_arrays([row]), _rows_arrays([strict])):
            assert mine.tobytes() == theirs.tobytes(), line
    # the corpus exercises all three outcomes
    assert accepted > 500 and refused_late > 100 and declined > 200, (accepted, refused_late, declined)


def test_check_rows_is_the_same_row_by_row_as_in_a_group():
    rows = [r for r in map(parse_fast, _random_lines(random.Random(5), 400)) if r is not None]
    table = get_table("pool-7ft")
    by_ids: dict = {}
    for r in rows:
        if r.table == "pool-7ft":
            by_ids.setdefault(r.ids, []).append(r)
    for group in by_ids.values():
        together = check_rows(table, *_rows_arrays(group))
        alone = [bool(check_rows(table, *_rows_arrays([r]))[0]) for r in group]
        assert together.tolist() == alone


def _batch(ids, B, rng, **kw):
    n = len(ids)
    xs = np.linspace(0.1, 0.9, n)
    pos = np.stack([np.stack([xs, rng.uniform(0.2, 1.8, n)], axis=1) for _ in range(B)])
    pos[:, :, 0] += rng.uniform(-0.01, 0.01, (B, n))
    z = np.zeros((B, n, 2))
    states = BallState(ids, pos, z, np.zeros((B, n, 3)), np.zeros((B, n), dtype=np.int64))
    strikes = np.stack([rng.uniform(0.0, 8.0, B), rng.uniform(0, 360, B), np.zeros(B), np.zeros(B), np.zeros(B)], 1)
    sb = rng.integers(-1, n, B)
    return simulate_batch("pool-7ft", states, strikes, sb, **kw)


@pytest.mark.parametrize("ids", [("cue", "1", "2", "3"), ("a%s", 'q"uote', "caf\u00e9", "\\", "%", "x")])
def test_response_lines_are_the_characters_of_dumps_of_response(ids):
    rng = np.random.default_rng(3)
    for kw in ({}, {"max_events": 3}):
        batch = _batch(ids, 40, rng, **kw)
        rids = [["s", "caf\u00e9", 'q"', "%d"][b % 4] if b % 3 == 0 else (None if b % 3 == 1 else b - 20)
                for b in range(40)]
        rids[0], rids[1] = 2 ** 63 - 1, -(2 ** 63 - 1)
        want = [dumps(response(rids[b], batch.result(b))) for b in range(40)]
        assert response_lines(rids, batch) == want
    assert batch.truncated.any() and (batch.first_hit < 0).any() and (batch.first_hit >= 0).any()


def test_response_lines_of_a_pocketing_batch():
    lines = (ROOT / "bench/data/racked_200.jsonl").read_bytes().splitlines()[:60]
    reqs = [parse_request(json.loads(l)) for l in lines]
    st = BallState(reqs[0].state.ids, np.stack([r.state.pos for r in reqs]), np.stack([r.state.vel for r in reqs]),
                   np.stack([r.state.spin for r in reqs]), np.stack([r.state.motion for r in reqs]))
    batch = simulate_batch(reqs[0].table, st, np.stack([r.strike.as_array() for r in reqs]), 0, models=reqs[0].models)
    assert (batch.state.pocket >= 0).any()
    rids = [r.id for r in reqs]
    assert response_lines(rids, batch) == [dumps(response(rids[b], batch.result(b))) for b in range(len(reqs))]


def test_workers_answer_the_edge_corpus_byte_for_byte_as_serial():
    lines = [l.replace(b"\n", b" ") for l in _edge_lines()] + _random_lines(random.Random(7), 300)
    text = b"".join(l + b"\n" for l in lines)
    main = "import sys; from cuelearn.cli.main import main; sys.exit(main(sys.argv[1:]))"
    serial = subprocess.run([sys.executable, "-c", main, "simulate"], input=text, capture_output=True, timeout=600)
    batched = subprocess.run([sys.executable, "-c", main, "simulate", "--workers", "2"], input=text,
                             capture_output=True, timeout=600)
    assert serial.returncode == batched.returncode == 1
    assert b"Traceback" not in batched.stderr
    assert serial.stdout == batched.stdout
    assert len(batched.stdout.splitlines()) == len(lines)


def _floats_over_magnitudes(rng, n):
    """n floats spread evenly over the magnitudes 1e-323 to 1e308 (both signs),
    with short and full-length digit strings, and the edge values."""
    mantissa = rng.uniform(1.0, 10.0, n)
    mantissa[: n // 4] = np.round(mantissa[: n // 4], 3)   # short decimal digits, as people type them
    x = np.where(rng.random(n) < 0.5, -1.0, 1.0) * mantissa * 10.0 ** rng.integers(-323, 308, n).astype(float)
    return np.concatenate([x, [0.0, -0.0, 5e-324, 1e-4, 1e16, np.nextafter(1e-4, 0), np.nextafter(1e16, 0)]])


def test_the_fast_writer_gives_reprs_characters_inside_its_range_and_is_not_used_outside():
    from cuelearn.physics.io import _REPR_PLAIN_MAX, _REPR_PLAIN_MIN, _fast_json

    to_json = _fast_json()[1]
    x = _floats_over_magnitudes(np.random.default_rng(11), 400_000)
    x = np.concatenate([x, np.random.default_rng(12).uniform(0, 3, 400_000)])  # table coordinates, m
    values = x.tolist()
    written = to_json(values).decode()[1:-1].split(",")
    mag = np.abs(x)
    inside = ((mag >= _REPR_PLAIN_MIN) & (mag < _REPR_PLAIN_MAX)) | (x == 0)
    same = np.array([w == repr(v) for w, v in zip(written, values)])
    assert same[inside].all()
    assert not same[~inside].all()   # outside, the characters differ: the range is needed


def test_the_fast_reader_gives_the_values_of_json_loads():
    from cuelearn.physics.io import _fast_json

    from_json = _fast_json()[0]
    rng = np.random.default_rng(13)
    x = _floats_over_magnitudes(rng, 100_000)
    texts = [fmt % v for v in x.tolist() for fmt in ("%r", "%.17g", "%.25e", "%.3g")]
    texts += ["1e400", "-1e400", "-0", "-0.0", "1E5", "0.1000000000000000055511151231257827", "9007199254740993",
              "2.4703282292062327e-324", "2.4703282292062328e-324", "123456789012345678901234567890"]
    for t in texts:
        a, b = from_json(t), json.loads(t)
        assert type(a) is type(b) and np.float64(a).tobytes() == np.float64(b).tobytes(), t


def test_response_lines_of_tables_with_floats_outside_the_fast_writers_range():
    import dataclasses

    batch = _batch(("cue", "1", "2"), 12, np.random.default_rng(4))
    pos = batch.state.pos.copy()
    odd = [1e-5, -1e-5, 5e-324, 0.0, -0.0, 1e16, 1.5e300, -2.5e-7, np.nextafter(1e-4, 0), float("nan"),
           float("inf"), 1e-4]
    for b, v in enumerate(odd):
        pos[b, b % 3, b % 2] = v
    duration = batch.duration.copy()
    duration[11] = 3e-6
    st = dataclasses.replace(batch.state, pos=pos)
    batch = dataclasses.replace(batch, state=st, duration=duration)
    rids = [f"t{b}" for b in range(12)]
    want = [dumps(response(rids[b], batch.result(b))) for b in range(12)]
    assert response_lines(rids, batch) == want
    assert sum('"error"' in w for w in want) == 2 and any("e-05" in w for w in want)
