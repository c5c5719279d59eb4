"""The cache of next-event candidates and the choice of the next event.

Candidate times are absolute (s): per ball for its motion transition, its
earliest cushion or jaw contact and its earliest pocket entry; per pair for
ball-ball contacts. Each ball's position polynomial (``motion.trajectory``)
is stored relative to ``t_ref``, the time its stored state refers to, so only
the balls an event touched are brought up to date and have their candidates
recomputed. Ties go to transitions, then pockets, then ball-ball collisions,
then cushions, each in ball order.

The cache is a tuple of arrays (numba has no mutable records that cache to
disk): ``(traj, t_ref, t_trans, trans_to, t_pair, t_cush, cush_kind,
cush_idx, t_pocket, pocket_idx)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import motion as mo
from .detect.ball_ball import ball_ball_time
from .detect.ball_cushion import jaw_time, linear_cushion_time
from .detect.ball_pocket import pocket_time
from .events import EV_BALL_BALL, EV_CUSHION, EV_JAW, EV_POCKET, EV_TRANSITION
from .motion import translating
from .params import P_R
from .state import POCKETED, ROLLING


@njit(cache=True)
def new(n: int):
    """An empty cache for n balls."""
    traj = np.zeros((n, 6))
    t_ref = np.zeros(n)
    t_trans = np.full(n, np.inf)
    trans_to = np.zeros(n, dtype=np.int64)
    t_pair = np.full((n, n), np.inf)
    t_cush = np.full(n, np.inf)
    cush_kind = np.zeros(n, dtype=np.int64)
    cush_idx = np.zeros(n, dtype=np.int64)
    t_pocket = np.full(n, np.inf)
    pocket_idx = np.zeros(n, dtype=np.int64)
    return traj, t_ref, t_trans, trans_to, t_pair, t_cush, cush_kind, cush_idx, t_pocket, pocket_idx


@njit(cache=True, inline="always")
def _reach(ax, ay, bx, by, m, T):
    """Upper bound (m) on how far a ball's centre moves within T seconds of its
    current trajectory. Rolling is straight and decelerating (|b|T - |a|T^2
    exactly); a sliding path may curve and even speed up (|b|T + |a|T^2)."""
    if not translating(m):
        return 0.0
    if T == np.inf:
        return np.inf
    b = np.sqrt(bx * bx + by * by) * T
    a = np.sqrt(ax * ax + ay * ay) * T * T
    return b - a if m == ROLLING else b + a


@njit(cache=True)
def _refresh_ball(i, t_now, state, cand, table, params):
    """Recompute every cached contact time that involves ball i (whose state
    is current: ``t_ref[i] == t_now``). Other balls' trajectories are stored
    relative to their own ``t_ref`` and shifted to ``t_now`` here."""
    pos, vel, spin, motion, _ = state
    traj, t_ref, t_trans, _, t_pair, t_cush, cush_kind, cush_idx, t_pocket, pocket_idx = cand
    lin, jaws, pockets = table
    n = pos.shape[0]
    R = params[P_R]
    mi = motion[i]
    if mi == POCKETED:
        for k in range(n):
            if k != i:
                t_pair[min(i, k), max(i, k)] = np.inf
        t_cush[i] = np.inf
        t_pocket[i] = np.inf
        return
    Ti = t_trans[i] - t_now if translating(mi) else np.inf
    ax, ay, bx, by, cx, cy = traj[i, 0], traj[i, 1], traj[i, 2], traj[i, 3], traj[i, 4], traj[i, 5]
    for k in range(n):
        if k == i:
            continue
        mk = motion[k]
        lo, hi = min(i, k), max(i, k)
        if mk == POCKETED or not (translating(mi) or translating(mk)):
            t_pair[lo, hi] = np.inf
            continue
        Tk = t_trans[k] - t_now if translating(mk) else np.inf
        T = min(Ti, Tk)
        # ball k's polynomial, re-based from t_ref[k] to t_now
        d = t_now - t_ref[k]
        kax, kay = traj[k, 0], traj[k, 1]
        kbx = traj[k, 2] + 2.0 * kax * d
        kby = traj[k, 3] + 2.0 * kay * d
        kcx = traj[k, 4] + (traj[k, 2] + kax * d) * d
        kcy = traj[k, 5] + (traj[k, 3] + kay * d) * d
        # cheap rejection: together they cannot close the gap within T
        gap = np.sqrt((kcx - cx) ** 2 + (kcy - cy) ** 2) - 2.0 * R
        if gap > 0.0 and gap > _reach(ax, ay, bx, by, mi, T) + _reach(kax, kay, kbx, kby, mk, T):
            t_pair[lo, hi] = np.inf
            continue
        if lo == i:
            dt = ball_ball_time(ax, ay, bx, by, cx, cy, kax, kay, kbx, kby, kcx, kcy, R, T)
        else:
            dt = ball_ball_time(kax, kay, kbx, kby, kcx, kcy, ax, ay, bx, by, cx, cy, R, T)
        t_pair[lo, hi] = t_now + dt
    t_cush[i] = np.inf
    t_pocket[i] = np.inf
    if not translating(mi):
        return
    # Only the earliest cushion (and pocket) contact is kept, so each search
    # is bounded by the best found so far, and by how far the ball can go.
    best = Ti
    reach = _reach(ax, ay, bx, by, mi, Ti)
    found = False
    for s in range(lin.shape[0]):
        seg = lin[s]
        ln = np.sqrt(seg[4] * seg[4] + seg[5] * seg[5])
        if abs(seg[4] * cx + seg[5] * cy + seg[6]) / ln - R > reach:
            continue
        dt = linear_cushion_time(ax, ay, bx, by, cx, cy, seg, R, best)
        if dt < best or (dt == best and not found):
            best = dt
            found = True
            cush_kind[i] = EV_CUSHION
            cush_idx[i] = s
    for s in range(jaws.shape[0]):
        jaw = jaws[s]
        if np.sqrt((cx - jaw[0]) ** 2 + (cy - jaw[1]) ** 2) - R - jaw[2] > reach:
            continue
        dt = jaw_time(ax, ay, bx, by, cx, cy, jaw, R, best)
        if dt < best or (dt == best and not found):
            best = dt
            found = True
            cush_kind[i] = EV_JAW
            cush_idx[i] = s
    t_cush[i] = t_now + best if found else np.inf
    best = Ti
    found = False
    for p in range(pockets.shape[0]):
        pk = pockets[p]
        if np.sqrt((cx - pk[0]) ** 2 + (cy - pk[1]) ** 2) - pk[2] > reach:
            continue
        dt = pocket_time(ax, ay, bx, by, cx, cy, pk, best)
        if dt < best or (dt == best and not found):
            best = dt
            found = True
            pocket_idx[i] = p
    t_pocket[i] = t_now + best if found else np.inf


@njit(cache=True)
def _refresh_motion(i, t_now, state, cand, params):
    """Ball i's trajectory polynomial and next transition, from its current state."""
    pos, vel, spin, motion, _ = state
    traj, _, t_trans, trans_to = cand[0], cand[1], cand[2], cand[3]
    dt, to = mo.next_transition(motion[i], vel, spin, i, params)
    t_trans[i] = t_now + dt
    trans_to[i] = to
    a = mo.trajectory(pos, vel, spin, motion[i], i, params)
    for c in range(6):
        traj[i, c] = a[c]


@njit(cache=True)
def fill(state, cand, table, params) -> None:
    """Every candidate from the state at t = 0."""
    n = state[0].shape[0]
    for i in range(n):
        _refresh_motion(i, 0.0, state, cand, params)
    for i in range(n):
        _refresh_ball(i, 0.0, state, cand, table, params)


@njit(cache=True)
def update(i: int, j: int, t_now: float, state, cand, table, params) -> None:
    """Candidates after an event that changed ball i (and ball j, or -1)."""
    _refresh_motion(i, t_now, state, cand, params)
    if j >= 0:
        _refresh_motion(j, t_now, state, cand, params)
    _refresh_ball(i, t_now, state, cand, table, params)
    if j >= 0:
        _refresh_ball(j, t_now, state, cand, table, params)


@njit(cache=True)
def next_event(cand):
    """(time, kind, ball, other) of the earliest candidate; time inf if none.
    other: the state after a transition, the other ball (the higher row), the
    cushion segment or jaw, or the pocket."""
    _, _, t_trans, trans_to, t_pair, t_cush, cush_kind, cush_idx, t_pocket, pocket_idx = cand
    n = t_trans.shape[0]
    t_ev = np.inf
    kind = 0
    bi = -1
    bj = -1
    for i in range(n):
        if t_trans[i] < t_ev:
            t_ev = t_trans[i]
            kind = EV_TRANSITION
            bi = i
    for i in range(n):
        if t_pocket[i] < t_ev:
            t_ev = t_pocket[i]
            kind = EV_POCKET
            bi = i
    for i in range(n):
        for k in range(i + 1, n):
            if t_pair[i, k] < t_ev:
                t_ev = t_pair[i, k]
                kind = EV_BALL_BALL
                bi = i
                bj = k
    for i in range(n):
        if t_cush[i] < t_ev:
            t_ev = t_cush[i]
            kind = cush_kind[i]
            bi = i
    if kind == EV_TRANSITION:
        other = trans_to[bi]
    elif kind == EV_POCKET:
        other = pocket_idx[bi]
    elif kind == EV_BALL_BALL:
        other = bj
    elif kind == EV_CUSHION or kind == EV_JAW:
        other = cush_idx[bi]
    else:
        other = -1
    return t_ev, kind, bi, other
