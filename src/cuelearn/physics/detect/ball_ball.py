"""Ball-ball collision time: ``|d(tau)|^2 = (2R)^2`` with ``d`` the quadratic
difference of the two centres' trajectories, a quartic in ``tau`` (pooltool's
``ball_ball_collision_coeffs``; Leckie & Greenspan 2006)."""

from __future__ import annotations

from numba import njit

from .ball_cushion import circle_contact_time


@njit(cache=True)
def ball_ball_time(
    ax1: float, ay1: float, bx1: float, by1: float, cx1: float, cy1: float,
    ax2: float, ay2: float, bx2: float, by2: float, cx2: float, cy2: float,
    R: float, T: float,
) -> float:
    """Time offset (s) until the balls touch, within (0, T]; 0 if they are
    touching (or overlapping) and approaching now; inf if not in the interval.

    In ball 1's frame, ball 2's centre follows the difference polynomial and
    the contact is that point reaching distance 2R from the origin."""
    return circle_contact_time(ax2 - ax1, ay2 - ay1, bx2 - bx1, by2 - by1, cx2 - cx1, cy2 - cy1, 0.0, 0.0, 2.0 * R, T)
