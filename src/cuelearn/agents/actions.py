"""Shots (power, angle) <-> the env's action encodings (section 2.1.4).

* ``vector``: ``(power, o2, o3)`` in [0, 1]^3, like sigmoid outputs; the env
  takes ``angle = atan2(2*o3 - 1, 2*o2 - 1)``, so (o2, o3) is a direction
  about the centre (0.5, 0.5). A shot is written with (o2, o3) on the circle
  of radius ``VECTOR_RADIUS`` = 0.4 about the centre: the targets then stay in
  [0.1, 0.9], where a sigmoid output is not saturated (the usual 0.1/0.9 target
  rule for sigmoid back-propagation), and any radius gives the env the same angle.
* ``angle``: ``(power, angle / 2pi)`` in [0, 1]^2 (not cyclic: 0 and 1 are the
  same shot, which is why the paper dropped it).

Angles are radians, counter-clockwise from +x, the direction the white is sent.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ACTION_ENCODINGS", "VECTOR_RADIUS", "action_size", "encode_shots", "decode_actions"]

ACTION_ENCODINGS: tuple[str, ...] = ("vector", "angle")
VECTOR_RADIUS = 0.4
TWO_PI = 2.0 * math.pi


def action_size(encoding: str) -> int:
    if encoding == "vector":
        return 3
    if encoding == "angle":
        return 2
    raise ValueError(f"unknown action encoding {encoding!r}; known: {', '.join(ACTION_ENCODINGS)}")


def encode_shots(power, angle, encoding: str) -> np.ndarray:
    """(B,) powers in [0, 1] and angles (rad) -> (B, action_size) actions."""
    p = np.clip(np.asarray(power, dtype=np.float64).reshape(-1), 0.0, 1.0)
    a = np.asarray(angle, dtype=np.float64).reshape(-1)
    if encoding == "vector":
        return np.stack([p, 0.5 + VECTOR_RADIUS * np.cos(a), 0.5 + VECTOR_RADIUS * np.sin(a)], axis=1)
    if encoding == "angle":
        return np.stack([p, np.mod(a, TWO_PI) / TWO_PI], axis=1)
    raise ValueError(f"unknown action encoding {encoding!r}; known: {', '.join(ACTION_ENCODINGS)}")


def decode_actions(actions, encoding: str) -> tuple[np.ndarray, np.ndarray]:
    """(B, action_size) actions -> powers in [0, 1] and angles in [0, 2pi),
    as the env reads them."""
    a = np.asarray(actions, dtype=np.float64).reshape(-1, action_size(encoding))
    p = np.clip(a[:, 0], 0.0, 1.0)
    if encoding == "vector":
        ang = np.arctan2(2.0 * a[:, 2] - 1.0, 2.0 * a[:, 1] - 1.0)
    else:
        ang = np.clip(a[:, 1], 0.0, 1.0) * TWO_PI
    return p, np.mod(ang, TWO_PI)
