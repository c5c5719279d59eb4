"""Observation and action encodings of the paper (sections 2.1.3 and 2.1.4).

Observations (chosen by name):

* ``tuples`` (default, the paper's best): for each red ``r1``..``r15``,
  ``(x_r, y_r, potted, x_w, y_w)``: 75 float32 values.
* ``positions``: ``(x, y, potted)`` for all 16 balls in ``BALL_IDS`` order
  (white first, then ``r1``..``r15``): 48 float32 values.
* ``gray``: the paper's grayscale top view, (128, 256) uint8, ``Box(0, 255)``.
* ``bgr``: the paper's top view, (128, 256, 3) uint8 BGR, ``Box(0, 255)``.

Positions are normalised to [0, 1]: ``x / table width``, ``y / table
length`` (physics frame: ``x`` across, ``y`` along the table). ``potted`` is
1.0 for a red off the table (potted, or left out of the layout) and 0.0
otherwise; a potted red's ``x`` and ``y`` are set to 0. The white is never
potted between turns (the rules put it back), so its flag is always 0.
Images: see ``cuelearn.render.topview`` for orientation and palette.

Actions (chosen by name), boxes of float32 in [0, 1] like sigmoid outputs:

* ``vector`` (default): ``(power, o2, o3)``; the cue angle (radians,
  counter-clockwise from +x) is ``atan2(2 o3 - 1, 2 o2 - 1)``: the sigmoid
  outputs are mapped to [-1, 1] before taking the angle, so every direction
  is reachable (``o2 = o3 = 0.5`` gives angle 0).
* ``angle``: ``(power, angle / 2 pi)``: the paper's first, non-cyclic output.

Decoding: a NaN or infinite component raises ``ValueError``; components
outside [0, 1] are clipped and the clip is reported (``info["action_clipped"]``).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from numba import njit

from ..game import BALL_IDS, N_REDS
from ..physics import POCKETED, Table, get_table
from ..render import TopView

__all__ = ["OBSERVATIONS", "ACTIONS", "ObservationEncoding", "ActionEncoding", "make_observation", "make_action"]

OBSERVATIONS = ("tuples", "positions", "gray", "bgr")
ACTIONS = ("vector", "angle")

_WHITE = BALL_IDS.index("white")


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
            shape = (self.view.height, self.view.width) + ((3,) if name == "bgr" else ())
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
            if self.name == "gray":
                self.view.render_gray(st, out=out[b])
            else:
                self.view.render(st, out=out[b])
        return out

    def encode(self, state) -> np.ndarray:
        """The observation of one state (a ``BallState`` of the game's 16 balls)."""
        if state.ids != BALL_IDS:
            raise ValueError("the observation encodings need the game's 16 balls in BALL_IDS order")
        if self.view is not None:
            return self.view.render_gray(state) if self.name == "gray" else self.view.render(state)
        return self.encode_batch(state.pos[None], state.motion[None])[0]


class ActionEncoding:
    """Decodes actions of one encoding into (power, angle in radians)."""

    def __init__(self, name: str):
        if name not in ACTIONS:
            raise ValueError(f"unknown action encoding {name!r}; choose one of {', '.join(ACTIONS)}")
        self.name = name
        k = 3 if name == "vector" else 2
        self.space = spaces.Box(0.0, 1.0, (k,), np.float32)

    def _decode_row(self, row: list[float]) -> tuple[float, float, bool]:
        # Plain floats and math.atan2, one row at a time, for the single env
        # and the vector env alike: numpy may vectorise transcendental
        # functions differently for different batch sizes, and a vector env
        # must decode bit-identically to the single env.
        clipped = False
        for v in row:
            if not math.isfinite(v):
                raise ValueError(f"action contains NaN or infinite values: {row}")
            if v < 0.0 or v > 1.0:
                clipped = True
        if clipped:
            row = [min(max(v, 0.0), 1.0) for v in row]
        if self.name == "vector":
            angle = math.atan2(2.0 * row[2] - 1.0, 2.0 * row[1] - 1.0)
        else:
            angle = row[1] * (2.0 * math.pi)
        return row[0], angle, clipped

    def decode_batch(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(B, k) actions -> power (B,), angle (B,) radians, clipped (B,) bool.

        Raises:
            ValueError: wrong shape, or a NaN or infinite value.
        """
        a = np.asarray(actions, dtype=np.float64)
        k = self.space.shape[0]
        if a.ndim != 2 or a.shape[1] != k:
            raise ValueError(f"{self.name} actions must have shape (B, {k}), got {a.shape}")
        rows = [self._decode_row(r) for r in a.tolist()]
        power = np.array([r[0] for r in rows], dtype=np.float64)
        angle = np.array([r[1] for r in rows], dtype=np.float64)
        clipped = np.array([r[2] for r in rows], dtype=bool)
        return power, angle, clipped

    def decode(self, action) -> tuple[float, float, bool]:
        """One action -> (power, angle in radians, clipped)."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.space.shape:
            raise ValueError(f"{self.name} action must have shape {self.space.shape}, got {a.shape}")
        return self._decode_row(a.tolist())

    def encode(self, power: float, angle: float) -> np.ndarray:
        """The action (float32) that decodes to ``power`` and ``angle`` (radians);
        for the vector encoding the direction vector has length 1/2 in [0,1]^2."""
        if self.name == "vector":
            v = [power, 0.5 + 0.5 * math.cos(angle), 0.5 + 0.5 * math.sin(angle)]
        else:
            v = [power, (angle % (2 * math.pi)) / (2 * math.pi)]
        return np.asarray(v, dtype=np.float32)


def make_observation(name: str, table: Table | str = "pool-7ft") -> ObservationEncoding:
    return ObservationEncoding(name, table)


def make_action(name: str) -> ActionEncoding:
    return ActionEncoding(name)
