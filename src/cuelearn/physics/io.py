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

``models``, ``strike`` and velocity/spin fields are optional; a ball given
velocity or spin starts sliding. Any problem with a request raises
``RequestError`` with one sentence that says what is wrong.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .engine import Models, ShotResult, Strike, validate_state
from .params import BallParams
from .state import BallState
from .table import TABLE_NAMES, Table, get_table

_BALL_FIELDS = ("x", "y", "vx", "vy", "wx", "wy", "wz")
_STRIKE_FIELDS = ("V0", "phi", "theta", "a", "b")


class RequestError(ValueError):
    """A malformed shot request; the message is one sentence for the user."""


@dataclass
class ShotRequest:
    id: object
    table: Table
    state: BallState
    strike: Strike | None
    models: Models


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RequestError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise RequestError(f"{what} must be finite, got {value!r}")
    return v


def parse_request(obj, params: BallParams = BallParams()) -> ShotRequest:
    """Validate a decoded request dict and turn it into simulator inputs."""
    if not isinstance(obj, dict):
        raise RequestError("a request must be a JSON object")
    rid = obj.get("id")
    table_name = obj.get("table", "pool-7ft")
    if table_name not in TABLE_NAMES:
        raise RequestError(f"unknown table {table_name!r}; known tables: {', '.join(TABLE_NAMES)}")
    table = get_table(table_name)
    models_obj = obj.get("models", {}) or {}
    if not isinstance(models_obj, dict):
        raise RequestError("models must be an object with ball_ball and cushion names")
    unknown = set(models_obj) - {"ball_ball", "cushion"}
    if unknown:
        raise RequestError(f"unknown model kind {sorted(unknown)[0]!r}; use ball_ball and cushion")
    try:
        models = Models(**{k: v for k, v in models_obj.items()})
    except (ValueError, TypeError) as exc:
        raise RequestError(str(exc)) from None
    balls = obj.get("balls")
    if not isinstance(balls, dict) or not balls:
        raise RequestError("balls must be a non-empty object of ball id -> {x, y, ...}")
    ids, rows = [], []
    for bid, b in balls.items():
        if not isinstance(b, dict):
            raise RequestError(f"ball {bid!r} must be an object with x and y")
        if "x" not in b or "y" not in b:
            raise RequestError(f"ball {bid!r} needs both x and y")
        extra = set(b) - set(_BALL_FIELDS)
        if extra:
            raise RequestError(f"ball {bid!r} has unknown field {sorted(extra)[0]!r}")
        rows.append([_number(b.get(f, 0.0), f"ball {bid!r} {f}") for f in _BALL_FIELDS])
        ids.append(str(bid))
    arr = np.array(rows, dtype=np.float64)
    state = BallState.from_arrays(ids, arr[:, 0:2], arr[:, 2:4], arr[:, 4:7])
    try:
        validate_state(table, state, params)
    except ValueError as exc:
        raise RequestError(str(exc)) from None
    strike = None
    s = obj.get("strike")
    if s is not None:
        if not isinstance(s, dict):
            raise RequestError("strike must be an object with ball, V0 and phi")
        if "ball" not in s:
            raise RequestError("strike needs the id of the ball to hit")
        if str(s["ball"]) not in ids:
            raise RequestError(f"strike ball {s['ball']!r} is not one of the balls")
        for req in ("V0", "phi"):
            if req not in s:
                raise RequestError(f"strike needs {req}")
        extra = set(s) - set(_STRIKE_FIELDS) - {"ball"}
        if extra:
            raise RequestError(f"strike has unknown field {sorted(extra)[0]!r}")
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
