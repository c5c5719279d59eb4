"""The shot request/response JSON of ``cuelearn simulate`` (a fixed contract).

Request::

    {"id": "s1", "table": "pool-7ft",
     "models": {"ball_ball": "frictionless-elastic", "cushion": "han-2005"},
     "balls": {"cue": {"x": 0.5, "y": 0.4, "vx": 0, "vy": 0, "wx": 0, "wy": 0, "wz": 0},
               "1": {"x": 0.5, "y": 1.5}},
     "strike": {"ball": "cue", "V0": 2.0, "phi": 90.0, "theta": 0.0, "a": 0.0, "b": 0.0}}

Response::

    {"id": "s1", "balls": {"cue": {"x": .., "y": .., "pocket": null}, ...},
     "events": 12, "duration": 3.21, "first_hit": "1", "cushion_hits": 2, "truncated": false}

``id`` (a string or an integer, echoed), ``table``, ``models``, ``strike``,
velocity/spin fields and ``tags`` (a list of strings for the caller, not
read) are optional; a ball given velocity or spin starts sliding. Every
other key, at any level, is refused. Numbers have physical ranges
(docs/physics.md, "Input ranges"). Any problem with a request raises
``RequestError`` with one sentence that says what is wrong.

``loads`` is the strict JSON reader the request lines and layout files go
through: UTF-8 only, no key twice in an object, bounded nesting and integer
length, so a hostile line costs a bounded amount of work and memory.
"""

from __future__ import annotations

import difflib
import json
import math
import operator
import re
from dataclasses import dataclass
from itertools import chain

import numpy as np

from .engine import PHI_MAX, SPEED_MAX, SPIN_MAX, V0_MAX, BatchResult, Models, ShotResult, Strike, validate_state
from .params import BallParams
from .state import BallState
from .table import TABLE_NAMES, Table, get_table

_BALL_FIELDS = ("x", "y", "vx", "vy", "wx", "wy", "wz")
_STRIKE_FIELDS = ("V0", "phi", "theta", "a", "b")
_REQUEST_KEYS = ("id", "table", "models", "balls", "strike", "tags")
_MODEL_KINDS = ("ball_ball", "cushion")

MAX_DEPTH = 32          # nesting of JSON arrays/objects
MAX_INT_DIGITS = 20     # digits of a JSON integer (an int64 has 19)
MAX_BALLS = 256         # balls in one request
ID_MAX = 2 ** 63 - 1    # magnitude of an integer request id

_TOKENS = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]')


class RequestError(ValueError):
    """A malformed shot request; the message is one sentence for the user."""


@dataclass
class ShotRequest:
    id: object
    table: Table
    state: BallState
    strike: Strike | None
    models: Models


# --------------------------------------------------------------------------
# strict JSON
# --------------------------------------------------------------------------


class _Refused(Exception):
    """Raised from inside json.loads' hooks; carries the sentence."""


def _parse_int(text: str) -> int:
    digits = len(text) - (text[0] == "-")
    if digits > MAX_INT_DIGITS:
        raise _Refused(f"has an integer of {digits:,} digits (at most {MAX_INT_DIGITS} are accepted)")
    return int(text)


class DuplicateKeyError(ValueError):
    """A JSON object names one key twice (``unique_keys``)."""


def unique_keys(pairs) -> dict:
    """``json.loads``' ``object_pairs_hook`` for JSON from outside: the one rule of every surface
    (``simulate``, ``cuelearn play``'s messages, the nodes' requests) is that a key given twice
    in one object is refused (``DuplicateKeyError``: "has the key 'k' twice in one object"),
    never that the last one wins."""
    out = {}
    for k, v in pairs:
        if k in out:
            raise DuplicateKeyError(f"has the key {k!r} twice in one object")
        out[k] = v
    return out


def _depth(text: str) -> int:
    depth = top = 0
    for m in _TOKENS.finditer(text):
        c = m.group()
        if c in "[{":
            depth += 1
            if depth > top:
                top = depth
                if top > MAX_DEPTH:
                    break
        elif c in "]}":
            depth -= 1
    return top


def loads(data: bytes | str, where: str, error: type[ValueError] = RequestError):
    """Decode one JSON document strictly; ``error(sentence)`` on any problem,
    the sentence starting with ``where`` (e.g. "line 3")."""
    if isinstance(data, (bytes, bytearray)):
        try:
            text = bytes(data).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise error(f"{where} is not valid UTF-8 (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None
    else:
        text = data
    # only a document with many brackets can nest deeply: count first, scan if needed
    if text.count("[") + text.count("{") > MAX_DEPTH and _depth(text) > MAX_DEPTH:
        raise error(f"{where} nests arrays or objects deeper than {MAX_DEPTH} levels")
    try:
        return json.loads(text, parse_int=_parse_int, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as exc:
        raise error(f"{where} is not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    except (_Refused, DuplicateKeyError) as exc:
        raise error(f"{where} {exc}") from None
    except RecursionError:
        raise error(f"{where} nests arrays or objects deeper than {MAX_DEPTH} levels") from None


# --------------------------------------------------------------------------
# requests
# --------------------------------------------------------------------------


def valid_id(rid) -> bool:
    """True for what a request id may be: a string, an integer of at most
    2^63 - 1 in magnitude, or null (absent)."""
    if rid is None or isinstance(rid, str):
        return True
    return isinstance(rid, int) and not isinstance(rid, bool) and abs(rid) <= ID_MAX


def request_id(obj):
    """The id of a decoded request to echo on its answer (None unless valid)."""
    rid = obj.get("id") if isinstance(obj, dict) else None
    return rid if valid_id(rid) else None


def _unknown(key: str, known, where: str) -> RequestError:
    close = difflib.get_close_matches(key, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return RequestError(f"{where} has unknown key {key!r}{hint}; known keys: {', '.join(known)}")


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RequestError(f"{what} must be a number, got {_short(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise RequestError(f"{what} must be finite, got {value!r}")
    return v


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def parse_request(obj, params: BallParams = BallParams()) -> ShotRequest:
    """Validate a decoded request dict and turn it into simulator inputs."""
    if not isinstance(obj, dict):
        raise RequestError("a request must be a JSON object")
    for key in obj:
        if key not in _REQUEST_KEYS:
            raise _unknown(key, _REQUEST_KEYS, "the request")
    rid = obj.get("id")
    if not valid_id(rid):
        raise RequestError(f"id must be a string or an integer of at most 2^63 - 1 in magnitude, got {_short(rid)}")
    tags = obj.get("tags", [])
    if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
        raise RequestError("tags must be a list of strings")
    table_name = obj.get("table", "pool-7ft")
    if not isinstance(table_name, str) or table_name not in TABLE_NAMES:
        raise RequestError(f"unknown table {_short(table_name)}; known tables: {', '.join(TABLE_NAMES)}")
    table = get_table(table_name)
    models_obj = obj.get("models", {})
    if not isinstance(models_obj, dict):
        raise RequestError("models must be an object with ball_ball and cushion names")
    for key in models_obj:
        if key not in _MODEL_KINDS:
            raise _unknown(key, _MODEL_KINDS, "models")
    for key, name in models_obj.items():
        if not isinstance(name, str):
            raise RequestError(f"models {key} must be a model name (a string), got {_short(name)}")
    try:
        models = Models(**models_obj)
    except ValueError as exc:
        raise RequestError(str(exc)) from None
    balls = obj.get("balls")
    if not isinstance(balls, dict) or not balls:
        raise RequestError("balls must be a non-empty object of ball id -> {x, y, ...}")
    if len(balls) > MAX_BALLS:
        raise RequestError(f"balls holds {len(balls):,} balls; at most {MAX_BALLS} are accepted")
    ids, rows = [], []
    for bid, b in balls.items():
        if not isinstance(b, dict):
            raise RequestError(f"ball {bid!r} must be an object with x and y")
        for key in b:
            if key not in _BALL_FIELDS:
                raise _unknown(key, _BALL_FIELDS, f"ball {bid!r}")
        if "x" not in b or "y" not in b:
            raise RequestError(f"ball {bid!r} needs both x and y")
        rows.append([_number(b.get(f, 0.0), f"ball {bid!r} {f}") for f in _BALL_FIELDS])
        ids.append(str(bid))
    arr = np.array(rows, dtype=np.float64)
    try:
        state = BallState.from_arrays(ids, arr[:, 0:2], arr[:, 2:4], arr[:, 4:7])
        validate_state(table, state, params)
    except ValueError as exc:
        raise RequestError(str(exc)) from None
    strike = None
    s = obj.get("strike")
    if s is not None:
        if not isinstance(s, dict):
            raise RequestError("strike must be an object with ball, V0 and phi")
        for key in s:
            if key != "ball" and key not in _STRIKE_FIELDS:
                raise _unknown(key, ("ball",) + _STRIKE_FIELDS, "strike")
        if "ball" not in s:
            raise RequestError("strike needs the id of the ball to hit")
        if not isinstance(s["ball"], (str, int)) or isinstance(s["ball"], bool) or str(s["ball"]) not in ids:
            raise RequestError(f"strike ball {_short(s['ball'])} is not one of the balls")
        for req in ("V0", "phi"):
            if req not in s:
                raise RequestError(f"strike needs {req}")
        vals = {f: _number(s.get(f, 0.0), f"strike {f}") for f in _STRIKE_FIELDS}
        try:
            strike = Strike(str(s["ball"]), **vals)
        except ValueError as exc:
            raise RequestError(str(exc)) from None
    return ShotRequest(rid, table, state, strike, models)


def response(rid, result: ShotResult) -> dict:
    """The response line for a simulated request."""
    st = result.state
    balls = {}
    for k, bid in enumerate(st.ids):
        p = int(st.pocket[k])
        balls[bid] = {"x": float(st.pos[k, 0]), "y": float(st.pos[k, 1]),
                      "pocket": result.table.pocket_ids[p] if p >= 0 else None}
    return {"id": rid, "balls": balls, "events": result.n_events, "duration": result.duration,
            "first_hit": result.first_hit_id, "cushion_hits": result.cushion_hits,
            "truncated": result.truncated}


def dumps(answer: dict) -> str:
    """One answer as one line of strict, ASCII-only JSON (no NaN or Infinity)."""
    try:
        return json.dumps(answer, allow_nan=False)
    except ValueError:
        return json.dumps({"id": answer.get("id") if valid_id(answer.get("id")) else None,
                           "error": "the answer holds a number that is not finite"})


# --------------------------------------------------------------------------
# the fast path: many well-formed requests at once (``cuelearn simulate --workers``)
# --------------------------------------------------------------------------
#
# ``parse_fast`` reads an ordinary line with the plain C JSON decoder and a few
# C-level checks, ``check_rows`` checks the physical ranges of a group of such
# lines with numpy, and ``response_lines`` writes a group's answers from one
# template. None of them ever says yes where ``loads`` + ``parse_request`` (or
# ``dumps(response(...))``) would say anything else: whatever they are unsure
# of (an error, an unusual form, a number near a bound) goes back to the
# sentence-giving path above, which decides. tests/test_simulate_fast.py holds
# them to that.

_REQUEST_KEY_SET = frozenset(_REQUEST_KEYS)
_BALL_FIELD_SET = frozenset(_BALL_FIELDS)
_STRIKE_KEY_SET = frozenset(("ball",) + _STRIKE_FIELDS)
_MODEL_KIND_SET = frozenset(_MODEL_KINDS)
_NUMBER_TYPES = frozenset((float, int))
_XY = operator.itemgetter("x", "y")
_EXACT_INT = 2 ** 53    # an integer of at most this magnitude converts to a float exactly
_DEFAULT_TABLE = "pool-7ft"
_models_seen: dict = {}  # the models object of each valid (kind, name) tuple met


@dataclass(slots=True)
class RequestRow:
    """A request as plain values (``parse_fast``): xy holds x, y per ball in
    row order (2n numbers), motion vx, vy, wx, wy, wz per ball (5n numbers)
    or None when every ball rests, strike V0, phi, theta, a, b or None."""

    id: object
    table: str
    models: Models
    ids: tuple
    xy: list
    motion: list | None
    strike: list | None
    strike_ball: str | None


def _plain_numbers(values) -> bool:
    """True when every value is a float or an integer small enough to be
    converted exactly (no bool, no string, no huge integer)."""
    kinds = set(map(type, values))
    if not kinds <= _NUMBER_TYPES:
        return False
    return int not in kinds or all(-_EXACT_INT <= v <= _EXACT_INT for v in values if type(v) is int)


def _fast_models(models_obj) -> Models | None:
    if not all(type(v) is str for v in models_obj.values()):
        return None
    key = tuple(models_obj.items())
    models = _models_seen.get(key)
    if models is None:
        if not models_obj.keys() <= _MODEL_KIND_SET:
            return None
        try:
            models = Models(**models_obj)
        except ValueError:
            return None
        _models_seen[key] = models  # only valid names are kept: the cache stays small
    return models


_fast_codec: list = []


def _fast_json():
    """``(from_json, to_json)`` of pydantic-core (a Rust JSON reader and
    writer, 3-4x faster than the json module here), imported on first use:
    loading it takes ~0.1-0.3 s that the commands without the fast path need
    not pay. Its reader gives the same values as ``json.loads`` for every
    line it accepts (correctly rounded floats, the same strings; it refuses
    some that ``json.loads`` accepts, e.g. a lone surrogate: those take the
    strict path). tests/test_simulate_fast.py holds both to that."""
    if not _fast_codec:
        from pydantic_core import from_json, to_json

        _fast_codec[:] = from_json, to_json
    return _fast_codec


def parse_fast(data: bytes) -> RequestRow | None:
    """The request on one input line as a ``RequestRow``, or None for anything
    but an ordinary well-formed request (then ``loads`` and ``parse_request``
    say what is wrong, or accept it after all). The physical ranges are left
    to ``check_rows``. A key given twice is caught by counting colons: a line
    holds at least one per key, more only inside strings (then: None)."""
    try:
        obj = _fast_json()[0](data)
    except Exception:  # noqa: BLE001 (any trouble at all: the strict reader decides)
        return None
    if type(obj) is not dict or not obj.keys() <= _REQUEST_KEY_SET:
        return None
    rid = obj.get("id")
    if rid is not None and type(rid) is not str and not (type(rid) is int and -ID_MAX <= rid <= ID_MAX):
        return None
    nkeys = len(obj)
    if "tags" in obj:
        tags = obj["tags"]
        if type(tags) is not list or not all(type(t) is str for t in tags):
            return None
    table = obj.get("table", _DEFAULT_TABLE)
    if type(table) is not str or table not in TABLE_NAMES:
        return None
    models_obj = obj.get("models", {})
    if type(models_obj) is not dict:
        return None
    models = _fast_models(models_obj)
    if models is None:
        return None
    nkeys += len(models_obj)
    balls = obj.get("balls")
    if type(balls) is not dict or not 0 < len(balls) <= MAX_BALLS:
        return None
    values = list(balls.values())
    if set(map(type, values)) != {dict}:
        return None
    lens = list(map(len, values))
    widest = max(lens)
    # (a ball of at most two keys that has x and y has no other key)
    if widest > 2 and not all(map(_BALL_FIELD_SET.issuperset, values)):
        return None
    nkeys += len(values) + sum(lens)
    try:
        xy = list(chain.from_iterable(map(_XY, values)))
    except KeyError:  # a ball without x or y
        return None
    motion = None
    if widest > 2:
        motion = [b.get(f, 0.0) for b in values for f in _BALL_FIELDS[2:]]
        if not _plain_numbers(motion):
            return None
    if not _plain_numbers(xy):
        return None
    strike = strike_ball = None
    s = obj.get("strike")
    if s is not None:
        if type(s) is not dict or not s.keys() <= _STRIKE_KEY_SET or "V0" not in s or "phi" not in s:
            return None
        strike_ball = s.get("ball")
        if type(strike_ball) is not str or strike_ball not in balls:
            return None
        strike = [s.get(f, 0.0) for f in _STRIKE_FIELDS]
        if not _plain_numbers(strike):
            return None
        nkeys += len(s)
    if data.count(b":") != nkeys:
        return None
    return RequestRow(rid, table, models, tuple(balls), xy, motion, strike, strike_ball)


def row_from_request(req: ShotRequest) -> RequestRow:
    """The ``RequestRow`` of a request ``parse_request`` accepted (the same numbers)."""
    st = req.state
    moving = np.concatenate([st.vel, st.spin], axis=1)
    strike = None if req.strike is None else req.strike.as_array().tolist()
    given = moving.view(np.uint64).any()  # -0.0 counts: it is what the physics gets
    return RequestRow(req.id, req.table.name, req.models, st.ids, st.pos.ravel().tolist(),
                      moving.ravel().tolist() if given else None, strike,
                      None if req.strike is None else str(req.strike.ball))


# A relative margin on the bounds checked with arrays: a number this close to a
# bound goes to the sentence-giving path, which decides exactly.
_MARGIN = 1e-9


def check_rows(table: Table, xy: np.ndarray, moving: np.ndarray, strikes: np.ndarray,
               params: BallParams = BallParams()) -> np.ndarray:
    """For B requests on ``table`` with the same balls, True where the request
    is surely inside every range ``parse_request`` checks: finite numbers,
    speed and spin (``SPEED_MAX``, ``SPIN_MAX``), on the cloth, no overlap,
    the strike's V0, phi, theta and tip offset. xy: (B, n, 2) m; moving: (B,
    n, 5) vx, vy (m/s), wx, wy, wz (rad/s); strikes: (B, 5) (zeros: none).
    False is no verdict: that request goes through ``parse_request``."""
    R = params.R
    ok = np.isfinite(xy).all(axis=(1, 2)) & np.isfinite(moving).all(axis=(1, 2)) & np.isfinite(strikes).all(axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        speed = np.sqrt((moving[:, :, 0:2] ** 2).sum(-1))
        spin = np.sqrt((moving[:, :, 2:5] ** 2).sum(-1))
        ok &= (speed <= SPEED_MAX * (1 - _MARGIN)).all(axis=1) & (spin <= SPIN_MAX * (1 - _MARGIN)).all(axis=1)
        x, y = xy[:, :, 0], xy[:, :, 1]
        m = _MARGIN * R
        ok &= ((x >= R + m) & (x <= table.width - R - m) & (y >= R + m) & (y <= table.length - R - m)).all(axis=1)
        V0, phi, theta, a, b = strikes.T
        ok &= (V0 >= 0) & (V0 <= V0_MAX) & (np.abs(phi) <= PHI_MAX) & (theta >= 0) & (theta < 90.0) \
            & (a * a + b * b < 1.0 - _MARGIN)
    n = xy.shape[1]
    if n > 1:  # squared distances against a squared bound (the margin covers the rounding)
        limit2 = ((2 * R - 1e-9) * (1 + _MARGIN)) ** 2
        x, y = xy[:, :, 0].T.copy(), xy[:, :, 1].T.copy()  # (n, B): ball i against the balls after it, all rows
        with np.errstate(invalid="ignore", over="ignore"):
            for i in range(n - 1):
                dx, dy = x[i + 1:] - x[i], y[i + 1:] - y[i]
                dx *= dx
                dy *= dy
                dx += dy
                ok &= (dx >= limit2).all(axis=0)
    return ok


_json_str = json.encoder.encode_basestring_ascii  # what json.dumps(a str) returns
# |x| in [_REPR_PLAIN_MIN, _REPR_PLAIN_MAX) (or x == 0): repr(x) has no exponent below
# 1e-4 to clash with, and pydantic-core's writer gives repr's characters (the same
# shortest round-trip digits; tests/test_simulate_fast.py checks millions)
_REPR_PLAIN_MIN, _REPR_PLAIN_MAX = 1e-4, 1e16


def response_lines(rids: list, batch: BatchResult) -> list[str]:
    """``dumps(response(rids[b], batch.result(b)))`` for every table b of the
    batch, written from one template (the same characters, much faster). The
    floats of the whole batch are written in one call of pydantic-core's
    ``to_json`` (``repr`` costs ~0.6 us a float, a third of the answers' time)
    wherever that gives ``repr``'s characters; a table with a float outside
    that range takes ``repr``, one with a float that is not finite ``dumps``."""
    st = batch.state
    B, n = st.pocket.shape
    if B == 0:
        return []
    ball = ", ".join(_json_str(bid).replace("%", "%%") + ': {"x": %s, "y": %s, "pocket": %s}' for bid in st.ids)
    template = '{"id": %s, "balls": {' + ball + '}, "events": %d, "duration": %s, "first_hit": %s, ' \
        '"cushion_hits": %d, "truncated": %s}'
    pockets = np.array([_json_str(p) for p in batch.table.pocket_ids] + ["null"], dtype=object)  # index -1: null
    hit_names = np.array([_json_str(bid) for bid in st.ids] + ["null"], dtype=object)
    floats = np.concatenate([st.pos.reshape(B, 2 * n), batch.duration.reshape(B, 1)], axis=1)  # x, y, ..., duration
    with np.errstate(invalid="ignore"):
        mag = np.abs(floats)
        plain = (((mag >= _REPR_PLAIN_MIN) & (mag < _REPR_PLAIN_MAX)) | (floats == 0)).all(axis=1)
    finite = np.isfinite(floats).all(axis=1)
    values = floats.tolist()
    text = _fast_json()[1](values).decode("ascii")  # "[[x,y,...],[...]]"
    digits = [row.split(",") for row in text[2:-2].split("],[")]
    for b in np.flatnonzero(~plain & finite).tolist():
        digits[b] = list(map(repr, values[b]))
    digits = np.array(digits, dtype=object).reshape(B, 2 * n + 1)
    cols = np.empty((B, 3 * n + 6), dtype=object)
    cols[:, 0] = [_json_str(r) if type(r) is str else json.dumps(r) for r in rids]
    cols[:, 1:3 * n + 1:3] = digits[:, 0:2 * n:2]
    cols[:, 2:3 * n + 1:3] = digits[:, 1:2 * n:2]
    cols[:, 3:3 * n + 1:3] = pockets[st.pocket]
    cols[:, -5] = batch.n_events
    cols[:, -4] = digits[:, -1]
    cols[:, -3] = hit_names[batch.first_hit]
    cols[:, -2] = batch.cushion_hits
    cols[:, -1] = np.where(batch.truncated, "true", "false")
    rows = cols.tolist()
    return [template % tuple(r) if f else dumps(response(rids[b], batch.result(b)))
            for b, (r, f) in enumerate(zip(rows, finite.tolist()))]
