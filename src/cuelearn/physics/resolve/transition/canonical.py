"""Motion transitions as pooltool 0.6.0's canonical resolvers: the ball takes
its new motion state; becoming spinning drops the velocity and the horizontal
spin (a rolling ball stops; only the z-spin is left), becoming stationary
drops everything. Sliding -> rolling changes nothing but the state: the slip
is zero by then (``motion.evolve`` brought the ball to that time)."""

from __future__ import annotations

from numba import njit

from ...state import SPINNING, STATIONARY


@njit(cache=True)
def resolve(vel, spin, motion, i: int, to: int, params) -> None:
    if to == SPINNING:
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0
        spin[i, 0] = 0.0
        spin[i, 1] = 0.0
    elif to == STATIONARY:
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0
        spin[i, 0] = 0.0
        spin[i, 1] = 0.0
        spin[i, 2] = 0.0
    motion[i] = to
