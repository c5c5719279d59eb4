"""A ball entering a pocket (pooltool 0.6.0's canonical ball-pocket resolver):
it stops at the pocket's centre, loses all spin and leaves play; ``pocket``
records which pocket took it."""

from __future__ import annotations

from numba import njit

from ...state import POCKETED


@njit(cache=True)
def resolve(pos, vel, spin, motion, pocket, i: int, p: int, pockets, params) -> None:
    pos[i, 0] = pockets[p, 0]
    pos[i, 1] = pockets[p, 1]
    vel[i, 0] = 0.0
    vel[i, 1] = 0.0
    spin[i, 0] = 0.0
    spin[i, 1] = 0.0
    spin[i, 2] = 0.0
    motion[i] = POCKETED
    pocket[i] = p
