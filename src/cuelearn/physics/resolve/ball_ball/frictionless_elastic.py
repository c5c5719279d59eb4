"""Frictionless, elastic, equal-mass ball-ball collision.

The balls exchange the components of their velocities along the line of
centres; tangential components and spins are unchanged (pooltool 0.6.0
``FrictionlessElastic``; Kiefl 2020, "pooltool theory", section 1).
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def resolve(pos, vel, spin, i: int, j: int, params) -> None:
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    d = math.sqrt(dx * dx + dy * dy)
    nx, ny = dx / d, dy / d
    # normal components of each velocity; swap them
    vin = vel[i, 0] * nx + vel[i, 1] * ny
    vjn = vel[j, 0] * nx + vel[j, 1] * ny
    dv = vjn - vin
    vel[i, 0] += dv * nx
    vel[i, 1] += dv * ny
    vel[j, 0] -= dv * nx
    vel[j, 1] -= dv * ny
