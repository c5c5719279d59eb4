"""Actions: shots (power, angle) <-> the action encodings (section 2.1.4).

* ``vector`` (default): ``(power, o2, o3)`` in [0, 1]^3, like sigmoid outputs;
  the shot's angle is ``atan2(2 o3 - 1, 2 o2 - 1)``: the outputs are mapped
  to [-1, 1] before taking the angle, so every direction is reachable. A shot
  is written with (o2, o3) on the circle of radius ``VECTOR_RADIUS`` = 0.4
  about the centre (0.5, 0.5): the targets then stay in [0.1, 0.9], where a
  sigmoid output is not saturated (the usual 0.1/0.9 target rule for sigmoid
  back-propagation); any radius decodes to the same angle.
* ``angle``: ``(power, angle / 2 pi)`` in [0, 1]^2: the paper's first output,
  not cyclic (0 and 1 are the same shot), which is why the paper dropped it.

Angles are radians, counter-clockwise from +x (the frame of
docs/physics.md), the direction the white is sent.

Decoding for the env (``ActionEncoding.decode_batch``): a NaN or infinite
component raises ``ValueError``; components outside [0, 1] are clipped and
the clip is reported. ``symmetric=True`` gives the same encoding on [-1, 1]
(``x -> (x + 1) / 2`` first), the normalised box that libraries such as
Stable-Baselines3 ask for.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

__all__ = ["ACTIONS", "VECTOR_RADIUS", "action_size", "encode_shots", "decode_actions", "ActionEncoding"]

ACTIONS: tuple[str, ...] = ("vector", "angle")
VECTOR_RADIUS = 0.4
TWO_PI = 2.0 * math.pi


def action_size(encoding: str) -> int:
    if encoding == "vector":
        return 3
    if encoding == "angle":
        return 2
    raise ValueError(f"unknown action encoding {encoding!r}; known: {', '.join(ACTIONS)}")


def encode_shots(power, angle, encoding: str) -> np.ndarray:
    """(B,) powers in [0, 1] and angles (rad) -> (B, action_size) actions."""
    p = np.clip(np.asarray(power, dtype=np.float64).reshape(-1), 0.0, 1.0)
    a = np.asarray(angle, dtype=np.float64).reshape(-1)
    if encoding == "vector":
        return np.stack([p, 0.5 + VECTOR_RADIUS * np.cos(a), 0.5 + VECTOR_RADIUS * np.sin(a)], axis=1)
    if encoding == "angle":
        return np.stack([p, np.mod(a, TWO_PI) / TWO_PI], axis=1)
    raise ValueError(f"unknown action encoding {encoding!r}; known: {', '.join(ACTIONS)}")


def decode_actions(actions, encoding: str) -> tuple[np.ndarray, np.ndarray]:
    """(B, action_size) actions -> powers in [0, 1] and angles in [0, 2pi)
    (vectorised; the env decodes row by row, ``ActionEncoding``)."""
    a = np.asarray(actions, dtype=np.float64).reshape(-1, action_size(encoding))
    p = np.clip(a[:, 0], 0.0, 1.0)
    if encoding == "vector":
        ang = np.arctan2(2.0 * a[:, 2] - 1.0, 2.0 * a[:, 1] - 1.0)
    else:
        ang = np.clip(a[:, 1], 0.0, 1.0) * TWO_PI
    return p, np.mod(ang, TWO_PI)


class ActionEncoding:
    """The env's side of an action encoding: its Gymnasium space and the
    decoding of actions into (power, angle in radians), row by row."""

    def __init__(self, name: str, symmetric: bool = False):
        self.size = action_size(name)
        self.name = name
        self.symmetric = bool(symmetric)
        lo = -1.0 if self.symmetric else 0.0
        self.space = spaces.Box(lo, 1.0, (self.size,), np.float32)

    def _decode_row(self, row: list[float]) -> tuple[float, float, bool]:
        # Plain floats and math.atan2, one row at a time, for the single env
        # and the vector env alike: numpy may vectorise transcendental
        # functions differently for different batch sizes, and a vector env
        # must decode bit-identically to the single env.
        if self.symmetric:
            row = [(v + 1.0) * 0.5 for v in row]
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
            angle = row[1] * TWO_PI
        return row[0], angle, clipped

    def decode_batch(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(B, k) actions -> power (B,), angle (B,) radians, clipped (B,) bool.

        Raises:
            ValueError: wrong shape, or a NaN or infinite value.
        """
        a = np.asarray(actions, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != self.size:
            raise ValueError(f"{self.name} actions must have shape (B, {self.size}), got {a.shape}")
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
        """The action (float32) that decodes to ``power`` and ``angle`` (radians)."""
        a = encode_shots([power], [angle], self.name)[0]
        return (2.0 * a - 1.0 if self.symmetric else a).astype(np.float32)
