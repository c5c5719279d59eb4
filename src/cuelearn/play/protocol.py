"""The WebSocket contract of ``cuelearn play``: the one place that reads the
client's messages and writes the server's (docs/play.md says the same).

Every message is one JSON object in one text frame, with a ``type``.

Client -> server:

* ``{"type": "new_game", "opponent": SPEC, "seed": INT, "player": NAME}``:
  ``opponent`` one of ``GET /api/opponents`` (or a builtin loader spec such
  as ``expert:rank=7``); ``seed`` (optional) an integer in [0, 2^63) that
  seeds the AI's shot noise; ``player`` (optional, default ``guest``) the
  human's name, 1-32 letters, digits, spaces or ``_.-``, which keys the
  adaptive opponent's rating.
* ``{"type": "shot", "power": P, "angle": A}``: ``power`` a number in
  [0, 1] (cue speed ``power * max_speed``), ``angle`` in radians,
  counter-clockwise from +x of the physics frame, the direction the white
  is sent (a finite number with ``|A| <= 4 pi``); only on the human's turn.

Server -> client: ``hello`` (once, on connecting: the table and how to draw
it), ``state``, ``shot`` and ``error`` (``{"type": "error", "error":
SENTENCE}``; nothing else changes). :func:`parse` raises
:class:`ProtocolError` with that sentence for anything malformed: not
JSON, not an object, an unknown type or field, a missing field, a value of
the wrong type, NaN or infinite or out of range, a message over
``MAX_MESSAGE_BYTES``.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import numpy as np

from ..game import BALL_IDS
from ..physics import POCKETED

__all__ = ["ProtocolError", "MAX_MESSAGE_BYTES", "MAX_SEED", "MAX_ANGLE", "DEFAULT_PLAYER", "FRAME_RATE",
           "parse", "balls_json", "error", "dumps"]

MAX_MESSAGE_BYTES = 64 * 1024
MAX_SEED = 2 ** 63
MAX_ANGLE = 4 * math.pi
MAX_SPEC = 200
DEFAULT_PLAYER = "guest"
FRAME_RATE = 60  # shot frames per second of simulated time
_NAME = re.compile(r"^[A-Za-z0-9_.\- ]{1,32}$")

# type -> (required fields, optional fields)
FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "new_game": (("opponent",), ("seed", "player")),
    "shot": (("power", "angle"), ()),
}


class ProtocolError(ValueError):
    """A malformed client message: one sentence, sent back as an ``error``."""


def _no_constants(name: str):
    raise ProtocolError(f"the message contains {name}, which is not a JSON number")


def _number(msg: dict, key: str) -> float:
    v = msg[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(f"{key} must be a number, got {json.dumps(v)[:40]}")
    x = float(v)
    if not math.isfinite(x):
        raise ProtocolError(f"{key} must be a finite number")
    return x


def parse(text: str | bytes) -> dict[str, Any]:
    """The client message ``text`` as a checked dict (module docstring):
    ``new_game`` gets ``seed`` (int or None) and ``player`` filled in;
    ``shot`` gets float ``power`` and ``angle``."""
    if isinstance(text, bytes):
        raise ProtocolError("messages must be JSON text frames, not binary")
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"the message is {size} bytes; a message may be at most {MAX_MESSAGE_BYTES} bytes")
    try:
        msg = json.loads(text, parse_constant=_no_constants)
    except ProtocolError:
        raise
    except (json.JSONDecodeError, RecursionError, UnicodeError) as exc:
        why = f" ({exc.msg} at position {exc.pos})" if isinstance(exc, json.JSONDecodeError) else ""
        raise ProtocolError(f"the message is not valid JSON{why}") from None
    if not isinstance(msg, dict):
        raise ProtocolError("a message must be a JSON object with a \"type\"")
    kind = msg.get("type")
    if kind not in FIELDS:
        shown = json.dumps(kind)[:40] if "type" in msg else "none"
        raise ProtocolError(f"unknown message type {shown}; the types are {', '.join(FIELDS)}")
    required, optional = FIELDS[kind]
    for key in required:
        if key not in msg:
            raise ProtocolError(f"a {kind} message needs {key!r}")
    extra = [k for k in msg if k != "type" and k not in required and k not in optional]
    if extra:
        raise ProtocolError(f"a {kind} message has no field {extra[0][:40]!r} (fields: "
                            f"{', '.join(required + optional)})")
    if kind == "shot":
        power, angle = _number(msg, "power"), _number(msg, "angle")
        if not 0.0 <= power <= 1.0:
            raise ProtocolError(f"power must lie in [0, 1], got {power:g}")
        if abs(angle) > MAX_ANGLE:
            raise ProtocolError(f"angle must be radians in [-4 pi, 4 pi], got {angle:g}")
        return {"type": kind, "power": power, "angle": angle}
    spec = msg["opponent"]
    if not isinstance(spec, str) or not spec.strip():
        raise ProtocolError("opponent must be a non-empty string (a spec of GET /api/opponents)")
    if len(spec) > MAX_SPEC:
        raise ProtocolError(f"opponent must be at most {MAX_SPEC} characters")
    seed = msg.get("seed")
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < MAX_SEED:
            raise ProtocolError("seed must be an integer in [0, 2^63)")
    player = msg.get("player", DEFAULT_PLAYER)
    if not isinstance(player, str) or not _NAME.match(player) or not player.strip():
        raise ProtocolError("player must be a name of 1-32 letters, digits, spaces, '_', '.' or '-'")
    return {"type": kind, "opponent": spec.strip(), "seed": seed, "player": player.strip()}


def balls_json(pos: np.ndarray, motion: np.ndarray, digits: int = 5) -> dict[str, list[float] | None]:
    """``{"white": [x, y], "r1": [x, y] or None, ...}`` (metres, rounded to
    ``digits``) of one table's positions (16, 2) and motion codes; a ball in a
    pocket is None."""
    out: dict[str, list[float] | None] = {}
    for k, b in enumerate(BALL_IDS):
        out[b] = None if motion[k] == POCKETED else [round(float(pos[k, 0]), digits), round(float(pos[k, 1]), digits)]
    return out


def error(sentence: str) -> dict[str, str]:
    return {"type": "error", "error": sentence}


def dumps(msg: dict) -> str:
    """One server message as JSON text (no NaN: every number sent is finite)."""
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)
