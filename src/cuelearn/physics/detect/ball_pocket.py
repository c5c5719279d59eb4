"""Ball-pocket time: a ball is potted the moment its centre comes within the
pocket radius of the pocket centre, at any speed (pooltool's
``ball_pocket_collision_coeffs`` and ``CanonicalBallPocket``)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .ball_cushion import circle_contact_time


@njit(cache=True)
def pocket_time(ax, ay, bx, by, cx, cy, pocket: np.ndarray, T: float) -> float:
    """Time offset (s) until the centre enters ``pocket`` = (cx, cy, radius, depth)
    within (0, T]; 0 if it is already inside; else inf."""
    dx = cx - pocket[0]
    dy = cy - pocket[1]
    if dx * dx + dy * dy <= pocket[2] * pocket[2]:
        return 0.0
    return circle_contact_time(ax, ay, bx, by, cx, cy, pocket[0], pocket[1], pocket[2], T)
