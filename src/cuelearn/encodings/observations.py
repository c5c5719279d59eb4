"""Observations: the paper's input encodings (section 2.1.3).

Observations (chosen by name):

* ``tuples`` (default, the paper's best): for each red ``r1``..``r15``,
  ``(x_r, y_r, potted, x_w, y_w)``: 75 float32 values.
* ``positions``: ``(x, y, potted)`` for all 16 balls in ``BALL_IDS`` order
  (white first, then ``r1``..``r15``): 48 float32 values.
* ``gray``: the paper's grayscale top view, (128, 256) uint8, ``Box(0, 255)``.
* ``gray-hwc``: the same with a channel axis, (128, 256, 1): what image
  policies of other libraries (Stable-Baselines3's ``CnnPolicy``) expect.
* ``bgr``: the paper's top view, (128, 256, 3) uint8 BGR, ``Box(0, 255)``.

Positions are normalised to [0, 1]: ``x / table width``, ``y / table
length`` (physics frame: ``x`` across, ``y`` along the table). ``potted`` is
1.0 for a red off the table (potted, or left out of the layout) and 0.0
otherwise; a potted red's ``x`` and ``y`` are set to 0. The white is never
potted between turns (the rules put it back), so its flag is always 0.
Images: see ``cuelearn.render.topview`` for orientation and palette.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from numba import njit

from ..game import BALL_IDS, N_REDS
from ..physics import POCKETED, Table, get_table
from ..render import TopView

__all__ = ["OBSERVATIONS", "ObservationEncoding", "observation_size"]

OBSERVATIONS: tuple[str, ...] = ("tuples", "positions", "gray", "bgr", "gray-hwc")
_GRAY = ("gray", "gray-hwc")


@njit(cache=True)
def _encode_positions(pos, motion, width, length, tuples, out):
    """Fill out (B, 75) [tuples] or (B, 48) [positions] from pos (B, 16, 2) m
    and motion (B, 16). Compiled: numpy on 16-ball arrays is all overhead."""
    B, n = motion.shape
    for b in range(B):
        xw = pos[b, 0, 0] / width
        yw = pos[b, 0, 1] / length
        for i in range(n):
            if motion[b, i] == POCKETED:
                x, y, p = 0.0, 0.0, 1.0
            else:
                x, y, p = pos[b, i, 0] / width, pos[b, i, 1] / length, 0.0
            if tuples:
                if i == 0:
                    continue
                k = 5 * (i - 1)
                out[b, k] = x
                out[b, k + 1] = y
                out[b, k + 2] = p
                out[b, k + 3] = xw
                out[b, k + 4] = yw
            else:
                out[b, 3 * i] = x
                out[b, 3 * i + 1] = y
                out[b, 3 * i + 2] = p


class ObservationEncoding:
    """Turns the game's ball state into the observation of one encoding.

    ``space`` is the Gymnasium space; :meth:`encode` takes one state (16 balls,
    ``BALL_IDS`` order), :meth:`encode_batch` stacked arrays of many tables.
    """

    def __init__(self, name: str, table: Table | str = "pool-7ft"):
        if name not in OBSERVATIONS:
            raise ValueError(f"unknown observation encoding {name!r}; choose one of {', '.join(OBSERVATIONS)}")
        self.name = name
        self.table = get_table(table) if isinstance(table, str) else table
        self.view: TopView | None = None
        if name == "tuples":
            self.space = spaces.Box(0.0, 1.0, (N_REDS * 5,), np.float32)
        elif name == "positions":
            self.space = spaces.Box(0.0, 1.0, (len(BALL_IDS) * 3,), np.float32)
        else:
            self.view = TopView(self.table)
            channels = {"bgr": (3,), "gray-hwc": (1,)}.get(name, ())
            shape = (self.view.height, self.view.width) + channels
            self.space = spaces.Box(0, 255, shape, np.uint8)

    def encode_batch(self, pos: np.ndarray, motion: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Observations of B tables from pos (B, 16, 2) m and motion (B, 16)."""
        B = pos.shape[0]
        if out is None:
            out = np.empty((B,) + self.space.shape, dtype=self.space.dtype)
        if self.name in ("tuples", "positions"):
            _encode_positions(np.ascontiguousarray(pos, dtype=np.float64), np.ascontiguousarray(motion, np.int64),
                              float(self.table.width), float(self.table.length), self.name == "tuples", out)
            return out
        from ..physics import BallState

        for b in range(B):
            st = BallState(BALL_IDS, pos[b], np.zeros_like(pos[b]), np.zeros((pos.shape[1], 3)), motion[b])
            if self.name in _GRAY:
                self.view.render_gray(st, out=out[b].reshape(self.space.shape[:2]))
            else:
                self.view.render(st, out=out[b])
        return out

    def encode(self, state) -> np.ndarray:
        """The observation of one state (a ``BallState`` of the game's 16 balls)."""
        if state.ids != BALL_IDS:
            raise ValueError("the observation encodings need the game's 16 balls in BALL_IDS order")
        if self.view is not None:
            if self.name in _GRAY:
                return self.view.render_gray(state).reshape(self.space.shape)
            return self.view.render(state)
        return self.encode_batch(state.pos[None], state.motion[None])[0]




def observation_size(name: str, table: Table | str = "pool-7ft") -> int:
    """Values in one observation of encoding ``name`` (a network's input size)."""
    return int(np.prod(ObservationEncoding(name, table).space.shape))
