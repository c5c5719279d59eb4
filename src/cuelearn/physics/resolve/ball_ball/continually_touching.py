"""The moving-together guard after a ball-ball collision.

After pooltool 0.6.0's ``resolve_continually_touching``: when a collision
leaves two balls with radial speeds within 1 cm/s of each other and aligned
velocities (a Newton's cradle, a ball following another), the pair would
collide again microseconds later, and again, without end. pooltool then
moves 10% of the chaser's radial momentum to the chased ball, which
separates them but adds kinetic energy; here the chaser only loses that 10%
of its radial speed, which separates them just the same while energy never
grows (docs/physics.md, "Deliberate differences from pooltool").
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def resolve(pos, vel, i: int, j: int) -> None:
    s1 = np.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
    s2 = np.sqrt(vel[j, 0] ** 2 + vel[j, 1] ** 2)
    if not (s1 > 0.0 and s2 > 0.0):
        return
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    d = np.sqrt(dx * dx + dy * dy)
    nx, ny = dx / d, dy / d
    v1 = vel[i, 0] * nx + vel[i, 1] * ny
    v2 = vel[j, 0] * nx + vel[j, 1] * ny
    cos_sim = (vel[i, 0] * vel[j, 0] + vel[i, 1] * vel[j, 1]) / (s1 * s2)
    if abs(v2 - v1) < 0.01 and cos_sim > 0.9:
        # ball i sits behind ball j along n: it is the chaser when v1 > v2
        # (already separating pairs are left alone)
        if v1 > v2:
            vel[i, 0] -= 0.1 * v1 * nx
            vel[i, 1] -= 0.1 * v1 * ny
