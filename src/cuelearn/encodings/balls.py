"""Ball positions of a table as the players read them (``Balls``), from a
game state, stacked arrays of many tables, an observation or an env info.

Positions are metres in the physics frame (docs/physics.md); a red off the
table (potted, or left out of the layout) has ``on_table`` False and its
row is ignored. Ball ids, the pocketed motion code and the table's size come
from ``game`` and ``physics``; nothing is repeated here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..game import BALL_IDS, N_REDS, RED_IDS, WHITE
from ..physics import POCKETED

__all__ = ["Balls", "balls_from_state", "balls_from_arrays", "balls_from_observation", "balls_from_info"]

_WHITE_ROW = BALL_IDS.index(WHITE)
_RED_ROWS = np.array([BALL_IDS.index(r) for r in RED_IDS])


@dataclass(frozen=True)
class Balls:
    """Ball positions on one table, metres in the table frame.

    white: (2,). reds: (15, 2), rows r1..r15. on_table: (15,) bool (False for
    reds off the table; their rows are ignored). width, length: the cloth (x, y extents).
    """

    white: np.ndarray
    reds: np.ndarray
    on_table: np.ndarray
    width: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "white", np.asarray(self.white, dtype=np.float64).reshape(2))
        object.__setattr__(self, "reds", np.asarray(self.reds, dtype=np.float64).reshape(-1, 2))
        object.__setattr__(self, "on_table", np.asarray(self.on_table, dtype=bool).reshape(-1))
        if self.reds.shape[0] != self.on_table.shape[0]:
            raise ValueError("reds and on_table must have one row per red")


def balls_from_arrays(pos: np.ndarray, motion: np.ndarray, table) -> list[Balls]:
    """One ``Balls`` per table from stacked game states: pos (B, 16, 2) m and
    motion (B, 16), balls in ``BALL_IDS`` order, on ``table`` (a physics Table)."""
    pos = np.asarray(pos, dtype=np.float64)
    motion = np.asarray(motion)
    on = motion[:, _RED_ROWS] != POCKETED
    return [Balls(pos[b, _WHITE_ROW], pos[b, _RED_ROWS], on[b], table.width, table.length)
            for b in range(pos.shape[0])]


def balls_from_state(state, table) -> Balls:
    """From a game ``BallState`` (ids ``white``, ``r1``..``r15``, any order; a red
    missing from it is off the table) on ``table`` (a physics Table)."""
    ids = list(state.ids)
    on = state.motion != POCKETED
    rows = [ids.index(r) if r in ids else -1 for r in RED_IDS]
    reds = np.array([state.pos[i] if i >= 0 else (0.0, 0.0) for i in rows])
    on_table = np.array([bool(on[i]) if i >= 0 else False for i in rows])
    return Balls(state.pos[ids.index(WHITE)], reds, on_table, table.width, table.length)


def balls_from_observation(obs, encoding: str, width: float, length: float) -> Balls:
    """From one ``tuples`` observation (per red: x_r, y_r, potted, x_w, y_w) or
    ``positions`` observation (per ball, white first: x, y, potted), positions
    normalised by the cloth's width (x) and length (y)."""
    a = np.asarray(obs, dtype=np.float64).reshape(-1)
    if encoding == "tuples":
        t = a.reshape(N_REDS, 5)
        reds = t[:, :2] * (width, length)
        on = t[:, 2] < 0.5
        white = t[0, 3:5] * (width, length)
    elif encoding == "positions":
        t = a.reshape(N_REDS + 1, 3)
        white = t[0, :2] * (width, length)
        reds = t[1:, :2] * (width, length)
        on = t[1:, 2] < 0.5
    else:
        raise ValueError(f"ball positions cannot be read from a {encoding!r} observation; "
                         "use the env info or the game state")
    return Balls(white, reds, on, width, length)


def balls_from_info(info: dict, width: float, length: float) -> Balls:
    """From a dict with ``balls``: {id: (x, y) or {"x", "y"}, metres} for the
    balls on the table (a red missing from it, or None, is off the table)."""
    balls = info.get("balls")
    if balls is None:
        raise ValueError("the info carries no 'balls' entry with ball positions")

    def xy(v):
        return (v["x"], v["y"]) if isinstance(v, dict) else tuple(v[:2])

    reds = np.zeros((N_REDS, 2))
    on = np.zeros(N_REDS, dtype=bool)
    for k, rid in enumerate(RED_IDS):
        if balls.get(rid) is not None:
            reds[k] = xy(balls[rid])
            on[k] = True
    return Balls(np.asarray(xy(balls[WHITE]), dtype=np.float64), reds, on, width, length)
