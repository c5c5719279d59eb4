"""One event resolved: the steps every model of a kind shares, then the model.

As pooltool 0.6.0's core collision classes do: bodies are first placed at
contact (``kiss``), then the kind's registered model (chosen by its code in
``codes``, see ``resolve/__init__.py``) changes velocities and spins, then a
ball-ball collision goes through the moving-together guard. Every collision
leaves the balls involved sliding.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..events import EV_BALL_BALL, EV_CUSHION, EV_JAW, EV_TRANSITION
from ..motion import translating
from ..params import P_R
from ..state import SLIDING
from . import BALL_BALL, CUSHION, POCKET, STRIKE, TRANSITION, kiss
from .ball_ball import continually_touching

# positions in the engine's model-code vector (Models.codes)
C_BALL_BALL, C_CUSHION, C_TRANSITION, C_POCKET, C_STRIKE = range(5)
N_CODES = 5

_ball_ball = BALL_BALL.dispatch
_cushion = CUSHION.dispatch
_transition = TRANSITION.dispatch
_pocket = POCKET.dispatch
_strike = STRIKE.dispatch


@njit(cache=True)
def strike(state, i: int, shot, codes, params) -> None:
    """Ball i struck by ``shot`` = (V0, phi, theta, a, b)."""
    _, vel, spin, motion, _ = state
    _strike(codes[C_STRIKE], vel, spin, motion, i, shot, params)


@njit(cache=True)
def ball_ball(state, i: int, j: int, codes, params) -> None:
    pos, vel, spin, motion, _ = state
    kiss.kiss_balls(pos, vel, i, j, params[P_R], translating(motion[i]), translating(motion[j]))
    _ball_ball(codes[C_BALL_BALL], pos, vel, spin, i, j, params)
    continually_touching.resolve(pos, vel, i, j)
    motion[i] = SLIDING
    motion[j] = SLIDING


@njit(cache=True)
def cushion(state, i: int, kind: int, s: int, table, codes, params) -> None:
    """Ball i against straight segment s (kind EV_CUSHION) or jaw s (EV_JAW)."""
    pos, vel, spin, motion, _ = state
    lin, jaws, _ = table
    R = params[P_R]
    moving = translating(motion[i])
    if kind == EV_CUSHION:
        kiss.kiss_line(pos, vel, i, lin, s, R, moving)
        ln = np.sqrt(lin[s, 4] ** 2 + lin[s, 5] ** 2)
        nx, ny = lin[s, 4] / ln, lin[s, 5] / ln
    else:
        kiss.kiss_circle(pos, vel, i, jaws[s, 0], jaws[s, 1], R + jaws[s, 2], moving)
        ex, ey = pos[i, 0] - jaws[s, 0], pos[i, 1] - jaws[s, 1]
        en = np.sqrt(ex * ex + ey * ey)
        nx, ny = ex / en, ey / en
    _cushion(codes[C_CUSHION], vel, spin, i, nx, ny, params)
    motion[i] = SLIDING


@njit(cache=True, inline="always")
def resolve_event(kind: int, i: int, other: int, state, table, codes, params) -> None:
    """Resolve the event ``(kind, i, other)`` found by ``candidates.next_event``
    (other: the state after a transition, the other ball, the cushion segment
    or jaw, the pocket)."""
    pos, vel, spin, motion, pocket = state
    if kind == EV_TRANSITION:
        _transition(codes[C_TRANSITION], vel, spin, motion, i, other, params)
    elif kind == EV_BALL_BALL:
        ball_ball(state, i, other, codes, params)
    elif kind == EV_CUSHION or kind == EV_JAW:
        cushion(state, i, kind, other, table, codes, params)
    else:  # EV_POCKET
        _pocket(codes[C_POCKET], pos, vel, spin, motion, pocket, i, other, table[2], params)
