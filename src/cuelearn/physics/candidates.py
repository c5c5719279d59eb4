"""The cache of next-event candidates and the choice of the next event.

Candidate times are absolute (s): per ball for its motion transition, its
earliest cushion or jaw contact and its earliest pocket entry; per pair for
ball-ball contacts. Each ball's position polynomial (``motion.trajectory``)
is stored relative to ``T_REF``, the time its stored state refers to, so only
the balls an event touched are brought up to date and have their candidates
recomputed. Ties go to transitions, then pockets, then ball-ball collisions,
then cushions, each in ball order.

The cache is a tuple of four arrays (numba has no mutable records that
cache to disk): ``(traj, t_pair, times, targets)``; ``times`` rows are
``T_REF, T_TRANS, T_CUSH, T_POCKET`` per ball, ``targets`` rows
``TRANS_TO, CUSH_KIND, CUSH_IDX, POCKET_IDX`` (the state after the
transition, EV_CUSHION or EV_JAW and which one, which pocket). Few arrays on
purpose: numba updates the reference count of every array an uninlined call
receives (atomically), and in this loop that cost was a third of the time.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import motion as mo
from .detect.ball_ball import ball_ball_time
from .detect.ball_cushion import circle_contact_time, linear_segment_time
from .detect.ball_pocket import pocket_entry_time
from .events import EV_BALL_BALL, EV_CUSHION, EV_JAW, EV_POCKET, EV_TRANSITION
from .motion import translating
from .params import P_R
from .state import POCKETED, ROLLING


T_REF, T_TRANS, T_CUSH, T_POCKET = range(4)
TRANS_TO, CUSH_KIND, CUSH_IDX, POCKET_IDX = range(4)


@njit(cache=True)
def new(n: int):
    """An empty cache for n balls."""
    traj = np.zeros((n, 6))
    t_pair = np.full((n, n), np.inf)
    times = np.full((4, n), np.inf)
    times[T_REF, :] = 0.0
    targets = np.zeros((4, n), dtype=np.int64)
    return traj, t_pair, times, targets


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
def _refresh_ball(i, t_now, pos, motion, traj, t_pair, times, targets, lin, jaws, pockets, params):
    """Recompute every cached contact time that involves ball i (whose state
    is current: ``times[T_REF, i] == t_now``). Other balls' trajectories are stored
    relative to their own ``T_REF`` time and shifted to ``t_now`` here."""
    n = pos.shape[0]
    R = params[P_R]
    mi = motion[i]
    if mi == POCKETED:
        for k in range(n):
            if k != i:
                t_pair[min(i, k), max(i, k)] = np.inf
        times[T_CUSH, i] = np.inf
        times[T_POCKET, i] = np.inf
        return
    Ti = times[T_TRANS, i] - t_now if translating(mi) else np.inf
    ax, ay, bx, by, cx, cy = traj[i, 0], traj[i, 1], traj[i, 2], traj[i, 3], traj[i, 4], traj[i, 5]
    for k in range(n):
        if k == i:
            continue
        mk = motion[k]
        lo, hi = min(i, k), max(i, k)
        if mk == POCKETED or not (translating(mi) or translating(mk)):
            t_pair[lo, hi] = np.inf
            continue
        Tk = times[T_TRANS, k] - t_now if translating(mk) else np.inf
        T = min(Ti, Tk)
        # ball k's polynomial, re-based from its T_REF time to t_now
        d = t_now - times[T_REF, k]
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
    times[T_CUSH, i] = np.inf
    times[T_POCKET, i] = np.inf
    if not translating(mi):
        return
    # Only the earliest cushion (and pocket) contact is kept, so each search
    # is bounded by the best found so far, and by how far the ball can go.
    best = Ti
    reach = _reach(ax, ay, bx, by, mi, Ti)
    found = False
    for s in range(lin.shape[0]):
        ln = np.sqrt(lin[s, 4] * lin[s, 4] + lin[s, 5] * lin[s, 5])
        if abs(lin[s, 4] * cx + lin[s, 5] * cy + lin[s, 6]) / ln - R > reach:
            continue
        dt = linear_segment_time(ax, ay, bx, by, cx, cy, lin[s, 0], lin[s, 1], lin[s, 2], lin[s, 3], lin[s, 4],
                                 lin[s, 5], lin[s, 6], lin[s, 7], R, best)
        if dt < best or (dt == best and not found):
            best = dt
            found = True
            targets[CUSH_KIND, i] = EV_CUSHION
            targets[CUSH_IDX, i] = s
    for s in range(jaws.shape[0]):
        if np.sqrt((cx - jaws[s, 0]) ** 2 + (cy - jaws[s, 1]) ** 2) - R - jaws[s, 2] > reach:
            continue
        dt = circle_contact_time(ax, ay, bx, by, cx, cy, jaws[s, 0], jaws[s, 1], R + jaws[s, 2], best)
        if dt < best or (dt == best and not found):
            best = dt
            found = True
            targets[CUSH_KIND, i] = EV_JAW
            targets[CUSH_IDX, i] = s
    times[T_CUSH, i] = t_now + best if found else np.inf
    best = Ti
    found = False
    for p in range(pockets.shape[0]):
        if np.sqrt((cx - pockets[p, 0]) ** 2 + (cy - pockets[p, 1]) ** 2) - pockets[p, 2] > reach:
            continue
        dt = pocket_entry_time(ax, ay, bx, by, cx, cy, pockets[p, 0], pockets[p, 1], pockets[p, 2], best)
        if dt < best or (dt == best and not found):
            best = dt
            found = True
            targets[POCKET_IDX, i] = p
    times[T_POCKET, i] = t_now + best if found else np.inf


@njit(cache=True)
def _refresh_motion(i, t_now, pos, vel, spin, motion, traj, times, targets, params):
    """Ball i's trajectory polynomial and next transition, from its current state."""
    dt, to = mo.next_transition(motion[i], vel, spin, i, params)
    times[T_TRANS, i] = t_now + dt
    targets[TRANS_TO, i] = to
    a = mo.trajectory(pos, vel, spin, motion[i], i, params)
    for c in range(6):
        traj[i, c] = a[c]


@njit(cache=True)
def fill(state, cand, table, params) -> None:
    """Every candidate from the state at t = 0."""
    pos, vel, spin, motion, _ = state
    traj, t_pair, times, targets = cand
    lin, jaws, pockets = table
    n = pos.shape[0]
    for i in range(n):
        _refresh_motion(i, 0.0, pos, vel, spin, motion, traj, times, targets, params)
    for i in range(n):
        _refresh_ball(i, 0.0, pos, motion, traj, t_pair, times, targets, lin, jaws, pockets, params)


@njit(cache=True, inline="always")
def update(i: int, j: int, t_now: float, state, cand, table, params) -> None:
    """Candidates after an event that changed ball i (and ball j, or -1)."""
    pos, vel, spin, motion, _ = state
    traj, t_pair, times, targets = cand
    lin, jaws, pockets = table
    _refresh_motion(i, t_now, pos, vel, spin, motion, traj, times, targets, params)
    if j >= 0:
        _refresh_motion(j, t_now, pos, vel, spin, motion, traj, times, targets, params)
    _refresh_ball(i, t_now, pos, motion, traj, t_pair, times, targets, lin, jaws, pockets, params)
    if j >= 0:
        _refresh_ball(j, t_now, pos, motion, traj, t_pair, times, targets, lin, jaws, pockets, params)


@njit(cache=True, inline="always")
def next_event(cand):
    """(time, kind, ball, other) of the earliest candidate; time inf if none.
    other: the state after a transition, the other ball (the higher row), the
    cushion segment or jaw, or the pocket."""
    _, t_pair, times, targets = cand
    n = times.shape[1]
    t_ev = np.inf
    kind = 0
    bi = -1
    bj = -1
    for i in range(n):
        if times[T_TRANS, i] < t_ev:
            t_ev = times[T_TRANS, i]
            kind = EV_TRANSITION
            bi = i
    for i in range(n):
        if times[T_POCKET, i] < t_ev:
            t_ev = times[T_POCKET, i]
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
        if times[T_CUSH, i] < t_ev:
            t_ev = times[T_CUSH, i]
            kind = targets[CUSH_KIND, i]
            bi = i
    if kind == EV_TRANSITION:
        other = targets[TRANS_TO, bi]
    elif kind == EV_POCKET:
        other = targets[POCKET_IDX, bi]
    elif kind == EV_BALL_BALL:
        other = bj
    elif kind == EV_CUSHION or kind == EV_JAW:
        other = targets[CUSH_IDX, bi]
    else:
        other = -1
    return t_ev, kind, bi, other
