"""Ball-ball collision time: ``|d(tau)|^2 = (2R)^2`` with ``d`` the quadratic
difference of the two centres' trajectories, a quartic in ``tau`` (pooltool's
``ball_ball_collision_coeffs``; Leckie & Greenspan 2006)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..roots import first_descending_root


@njit(cache=True)
def ball_ball_time(
    ax1: float, ay1: float, bx1: float, by1: float, cx1: float, cy1: float,
    ax2: float, ay2: float, bx2: float, by2: float, cx2: float, cy2: float,
    R: float, T: float,
) -> float:
    """Time offset (s) until the balls touch, within (0, T]; 0 if they are
    touching (or overlapping) and approaching now; inf if not in the interval."""
    Ax = ax2 - ax1
    Ay = ay2 - ay1
    Bx = bx2 - bx1
    By = by2 - by1
    Cx = cx2 - cx1
    Cy = cy2 - cy1
    contact = 2.0 * R
    dist = math.sqrt(Cx * Cx + Cy * Cy)
    if dist - contact <= 0.0 and (Cx * Bx + Cy * By) < 0.0:
        return 0.0  # in contact and the gap is closing
    # Cheap rejection: neither ball can travel far enough within T.
    if dist > contact and T != np.inf:
        reach = math.sqrt(Bx * Bx + By * By) * T + math.sqrt(Ax * Ax + Ay * Ay) * T * T
        if dist - contact > reach:
            return np.inf
    c4 = Ax * Ax + Ay * Ay
    c3 = 2.0 * (Ax * Bx + Ay * By)
    c2 = Bx * Bx + By * By + 2.0 * (Ax * Cx + Ay * Cy)
    c1 = 2.0 * (Bx * Cx + By * Cy)
    c0 = Cx * Cx + Cy * Cy - contact * contact
    if c0 <= 0.0 and c1 < 0.0:
        return 0.0
    return first_descending_root(c4, c3, c2, c1, c0, T)
