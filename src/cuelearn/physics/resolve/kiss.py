"""Placing bodies exactly at contact before a collision is resolved.

pooltool 0.6.0 (``CoreBallBallCollision.make_kiss``,
``CoreBallLCushionCollision.make_kiss``) first moves the bodies so they are
separated by a tiny spacer (``MIN_DIST`` = 1e-6 m): then rounding in the
detected time can never leave them overlapping after the collision.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MIN_DIST = 1e-6


@njit(cache=True)
def _smallest_magnitude_root(a: float, b: float, c: float) -> float:
    """Real root of a t^2 + b t + c of smallest magnitude (nan if none)."""
    if a == 0.0:
        return -c / b if b != 0.0 else np.nan
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return np.nan
    sq = math.sqrt(disc)
    q = -0.5 * (b + sq) if b >= 0.0 else -0.5 * (b - sq)
    r1 = q / a
    r2 = c / q if q != 0.0 else r1
    return r1 if abs(r1) < abs(r2) else r2


@njit(cache=True)
def kiss_balls(pos, vel, i: int, j: int, R: float, i_moving: bool, j_moving: bool) -> None:
    """Separate balls i and j to 2R + MIN_DIST: along their velocities when
    that moves them little, else symmetrically along the line of centres."""
    target = 2.0 * R + MIN_DIST
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    use_fallback = not (i_moving or j_moving)
    if not use_fallback:
        Bx = vel[j, 0] - vel[i, 0]
        By = vel[j, 1] - vel[i, 1]
        t = _smallest_magnitude_root(Bx * Bx + By * By, 2.0 * (Bx * dx + By * dy), dx * dx + dy * dy - target * target)
        if math.isnan(t):
            use_fallback = True
        else:
            # midpoint shift of the velocity-based correction
            mx = 0.5 * t * (vel[i, 0] + vel[j, 0])
            my = 0.5 * t * (vel[i, 1] + vel[j, 1])
            if math.sqrt(mx * mx + my * my) > 5.0 * MIN_DIST:
                use_fallback = True
            else:
                pos[i, 0] += t * vel[i, 0]
                pos[i, 1] += t * vel[i, 1]
                pos[j, 0] += t * vel[j, 0]
                pos[j, 1] += t * vel[j, 1]
    if use_fallback:
        d = math.sqrt(dx * dx + dy * dy)
        if d == 0.0:
            dx, dy, d = 1.0, 0.0, 1.0
        corr = 0.5 * (target - d) / d
        pos[i, 0] -= corr * dx
        pos[i, 1] -= corr * dy
        pos[j, 0] += corr * dx
        pos[j, 1] += corr * dy


@njit(cache=True)
def kiss_line(pos, vel, i: int, lin: np.ndarray, s: int, R: float, moving: bool) -> None:
    """Put ball i at R + MIN_DIST from straight cushion segment ``lin[s]``."""
    p1x, p1y, p2x, p2y, lx, ly = lin[s, 0], lin[s, 1], lin[s, 2], lin[s, 3], lin[s, 4], lin[s, 5]
    ln = math.sqrt(lx * lx + ly * ly)
    nx, ny = lx / ln, ly / ln
    x, y = pos[i, 0], pos[i, 1]
    target = R + MIN_DIST
    if moving:
        vx, vy = vel[i, 0], vel[i, 1]
        if nx * vx + ny * vy < 0.0:
            nx, ny = -nx, -ny
        d0 = (x - p1x) * nx + (y - p1y) * ny
        vn = vx * nx + vy * ny
        if vn != 0.0:
            t1 = (target - d0) / vn
            t2 = (-target - d0) / vn
            t = t1 if abs(t1) < abs(t2) else t2
            if math.sqrt((t * vx) ** 2 + (t * vy) ** 2) <= 5.0 * MIN_DIST:
                pos[i, 0] = x + t * vx
                pos[i, 1] = y + t * vy
                return
    # fallback: along the geometric normal from the closest point on the line
    dx, dy = p2x - p1x, p2y - p1y
    s = ((x - p1x) * dx + (y - p1y) * dy) / (dx * dx + dy * dy)
    qx, qy = p1x + s * dx, p1y + s * dy
    ex, ey = x - qx, y - qy
    en = math.sqrt(ex * ex + ey * ey)
    if en > 0.0:
        pos[i, 0] = qx + target * ex / en
        pos[i, 1] = qy + target * ey / en


@njit(cache=True)
def kiss_circle(pos, vel, i: int, ox: float, oy: float, radius: float, moving: bool) -> None:
    """Put ball i's centre at ``radius`` + MIN_DIST from (ox, oy) (a jaw:
    radius = R + jaw radius)."""
    target = radius + MIN_DIST
    x, y = pos[i, 0], pos[i, 1]
    dx, dy = x - ox, y - oy
    if moving:
        vx, vy = vel[i, 0], vel[i, 1]
        t = _smallest_magnitude_root(vx * vx + vy * vy, 2.0 * (dx * vx + dy * vy), dx * dx + dy * dy - target * target)
        if not math.isnan(t) and math.sqrt((t * vx) ** 2 + (t * vy) ** 2) <= 5.0 * MIN_DIST:
            pos[i, 0] = x + t * vx
            pos[i, 1] = y + t * vy
            return
    d = math.sqrt(dx * dx + dy * dy)
    if d > 0.0:
        pos[i, 0] = ox + target * dx / d
        pos[i, 1] = oy + target * dy / d
