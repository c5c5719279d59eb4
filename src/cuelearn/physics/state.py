"""Struct-of-arrays ball state.

One row per ball: position ``pos`` (x, y in metres, table frame), velocity
``vel`` (m/s), angular velocity ``spin`` (wx, wy, wz in rad/s) and the motion
state ``motion``. Codes follow pooltool: stationary 0, spinning 1, sliding 2,
rolling 3, pocketed 4. ``pocket`` is the index of the pocket a ball went into
(-1 if none). A batch of tables stacks the same arrays with a leading axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

STATIONARY = 0
SPINNING = 1
SLIDING = 2
ROLLING = 3
POCKETED = 4
MOTION_NAMES = ("stationary", "spinning", "sliding", "rolling", "pocketed")


@dataclass
class BallState:
    """State of ``n`` balls on one table (or ``(B, n)`` for a batch).

    ids: ball identifiers, in row order.
    pos: (n, 2) metres. vel: (n, 2) m/s. spin: (n, 3) rad/s.
    motion: (n,) int64 motion codes. pocket: (n,) int64 pocket index or -1.
    """

    ids: tuple[str, ...]
    pos: np.ndarray
    vel: np.ndarray
    spin: np.ndarray
    motion: np.ndarray
    pocket: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.pos = np.ascontiguousarray(self.pos, dtype=np.float64)
        self.vel = np.ascontiguousarray(self.vel, dtype=np.float64)
        self.spin = np.ascontiguousarray(self.spin, dtype=np.float64)
        self.motion = np.ascontiguousarray(self.motion, dtype=np.int64)
        if self.pocket is None:
            self.pocket = np.full(self.motion.shape, -1, dtype=np.int64)
        self.pocket = np.ascontiguousarray(self.pocket, dtype=np.int64)
        self.ids = tuple(self.ids)
        n = len(self.ids)
        if len(set(self.ids)) != n:
            seen = set()
            dup = next(b for b in self.ids if b in seen or seen.add(b))
            raise ValueError(f"ball id {dup!r} is used by more than one ball; ids must be unique")
        if self.pos.shape[-2:] != (n, 2) or self.vel.shape[-2:] != (n, 2) or self.spin.shape[-2:] != (n, 3):
            raise ValueError("pos, vel and spin must have shapes (n, 2), (n, 2), (n, 3) for n ids")

    @classmethod
    def at_rest(cls, ids, xy) -> "BallState":
        """Balls resting at the given (n, 2) positions (metres)."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        n = xy.shape[0]
        return cls(tuple(ids), xy, np.zeros((n, 2)), np.zeros((n, 3)), np.zeros(n, dtype=np.int64))

    @classmethod
    def from_arrays(cls, ids, pos, vel=None, spin=None, pocketed=None) -> "BallState":
        """Balls with given positions, velocities and spins; a ball with any
        velocity or spin starts sliding (as in pooltool), others rest.
        ``pocketed`` (bool per ball) marks balls already off the table."""
        pos = np.asarray(pos, dtype=np.float64).reshape(-1, 2)
        n = pos.shape[0]
        vel = np.zeros((n, 2)) if vel is None else np.asarray(vel, dtype=np.float64).reshape(n, 2)
        spin = np.zeros((n, 3)) if spin is None else np.asarray(spin, dtype=np.float64).reshape(n, 3)
        moving = np.any(vel != 0, axis=1) | np.any(spin != 0, axis=1)
        motion = np.where(moving, SLIDING, STATIONARY).astype(np.int64)
        if pocketed is not None:
            motion = np.where(np.asarray(pocketed, dtype=bool), POCKETED, motion)
        return cls(tuple(ids), pos, vel, spin, motion)

    @property
    def n(self) -> int:
        return len(self.ids)

    def index(self, ball_id: str) -> int:
        try:
            return self.ids.index(ball_id)
        except ValueError:
            raise KeyError(f"unknown ball id {ball_id!r}") from None

    def copy(self) -> "BallState":
        return BallState(self.ids, self.pos.copy(), self.vel.copy(), self.spin.copy(), self.motion.copy(), self.pocket.copy())

    @property
    def on_table(self) -> np.ndarray:
        return self.motion != POCKETED
