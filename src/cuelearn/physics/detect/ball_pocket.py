"""Ball-pocket time: a ball is potted the moment its centre comes within the
pocket radius of the pocket centre, at any speed (pooltool's
``ball_pocket_collision_coeffs`` and ``CanonicalBallPocket``)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .ball_cushion import circle_contact_time


@njit(cache=True)
def pocket_time(ax, ay, bx, by, cx, cy, pockets: np.ndarray, p: int, T: float) -> float:
    """Time offset (s) until the centre enters ``pockets[p]`` = (cx, cy, radius,
    depth) within (0, T]; 0 if it is already inside; else inf."""
    return pocket_entry_time(ax, ay, bx, by, cx, cy, pockets[p, 0], pockets[p, 1], pockets[p, 2], T)


@njit(cache=True)
def pocket_entry_time(ax, ay, bx, by, cx, cy, px: float, py: float, pr: float, T: float) -> float:
    """``pocket_time`` with the pocket given as scalars (what the event loop calls)."""
    dx = cx - px
    dy = cy - py
    if dx * dx + dy * dy <= pr * pr:
        return 0.0
    return circle_contact_time(ax, ay, bx, by, cx, cy, px, py, pr, T)
