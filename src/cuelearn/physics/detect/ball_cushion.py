"""Ball-cushion collision times.

Straight cushion segment: the line ``f(x, y) = lx x + ly y + l0``; a ball
touches it when its centre is ``R |(lx, ly)|`` from the line, on the segment's
playing side (pooltool's ``direction``: 0 = the side where f < 0, 1 = f > 0,
2 = both), and only where the centre projects onto the segment. Along a
quadratic trajectory that is a quadratic in ``tau``.

Rounded cushion end (jaw), a circle of radius ``rho`` at ``c``: contact at
``|r(tau) - c| = R + rho``, a quartic.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..roots import first_descending_root


@njit(cache=True)
def _linear_side(ax, ay, bx, by, cx, cy, p1x, p1y, p2x, p2y, lx, ly, l0, side, R, T):
    # g(tau) = side * f(r(tau)) - R |l| ; the playing side has g > 0
    norm = math.sqrt(lx * lx + ly * ly)
    c2 = side * (lx * ax + ly * ay)
    c1 = side * (lx * bx + ly * by)
    c0 = side * (lx * cx + ly * cy + l0) - R * norm
    if c0 > 0.0 and T != np.inf:
        # cheap rejection: the ball cannot travel as far as the line within T
        reach = math.sqrt(bx * bx + by * by) * T + math.sqrt(ax * ax + ay * ay) * T * T
        if c0 > reach * norm:
            return np.inf
    dx = p2x - p1x
    dy = p2y - p1y
    dd = dx * dx + dy * dy
    if -R * norm <= c0 <= 0.0 and c1 < 0.0:
        # closer than R to the line and approaching: a contact now if the centre
        # projects onto the segment
        s = ((cx - p1x) * dx + (cy - p1y) * dy) / dd
        if 0.0 <= s <= 1.0:
            return 0.0
    tau = first_descending_root(0.0, 0.0, c2, c1, c0, T)
    if tau == np.inf:
        return tau
    # the contact must lie on the segment (projection parameter in [0, 1])
    x = cx + bx * tau + ax * tau * tau
    y = cy + by * tau + ay * tau * tau
    s = ((x - p1x) * dx + (y - p1y) * dy) / dd
    if 0.0 <= s <= 1.0:
        return tau
    return np.inf


@njit(cache=True)
def linear_cushion_time(ax, ay, bx, by, cx, cy, lin: np.ndarray, s: int, R: float, T: float) -> float:
    """Time offset (s) until the ball meets straight segment ``lin[s]`` =
    (p1x, p1y, p2x, p2y, lx, ly, l0, direction) within (0, T], else inf."""
    return linear_segment_time(ax, ay, bx, by, cx, cy, lin[s, 0], lin[s, 1], lin[s, 2], lin[s, 3], lin[s, 4],
                               lin[s, 5], lin[s, 6], lin[s, 7], R, T)


@njit(cache=True)
def linear_segment_time(ax, ay, bx, by, cx, cy, p1x, p1y, p2x, p2y, lx, ly, l0, direction, R, T) -> float:
    """``linear_cushion_time`` with the segment given as scalars (what the
    event loop calls: an array argument costs two atomic reference-count
    updates per call, which in this hot loop was a third of the time)."""
    t = np.inf
    if direction == 1.0 or direction == 2.0:
        t = _linear_side(ax, ay, bx, by, cx, cy, p1x, p1y, p2x, p2y, lx, ly, l0, 1.0, R, T)
    if direction == 0.0 or direction == 2.0:
        t = min(t, _linear_side(ax, ay, bx, by, cx, cy, p1x, p1y, p2x, p2y, lx, ly, l0, -1.0, R, T))
    return t


@njit(cache=True)
def circle_contact_time(ax, ay, bx, by, cx, cy, ox: float, oy: float, radius: float, T: float) -> float:
    """First time (s) in (0, T] the centre's distance to (ox, oy) falls to
    ``radius``; 0 if it is within it and approaching now; else inf."""
    Cx = cx - ox
    Cy = cy - oy
    c1 = 2.0 * (bx * Cx + by * Cy)
    c0 = Cx * Cx + Cy * Cy - radius * radius
    if c0 <= 0.0 and c1 < 0.0:
        return 0.0
    c4 = ax * ax + ay * ay
    if c0 > 0.0 and T != np.inf:
        # cheap rejection: the centre cannot travel that far within T
        reach = math.sqrt(bx * bx + by * by) * T + math.sqrt(c4) * T * T
        if math.sqrt(Cx * Cx + Cy * Cy) - radius > reach:
            return np.inf
    c3 = 2.0 * (ax * bx + ay * by)
    c2 = bx * bx + by * by + 2.0 * (ax * Cx + ay * Cy)
    return first_descending_root(c4, c3, c2, c1, c0, T)


@njit(cache=True)
def jaw_time(ax, ay, bx, by, cx, cy, jaws: np.ndarray, s: int, R: float, T: float) -> float:
    """Time offset (s) until the ball meets rounded cushion ``jaws[s]`` = (cx, cy, rho)
    (the event loop calls ``circle_contact_time`` with radius R + rho itself)."""
    return circle_contact_time(ax, ay, bx, by, cx, cy, jaws[s, 0], jaws[s, 1], R + jaws[s, 2], T)
