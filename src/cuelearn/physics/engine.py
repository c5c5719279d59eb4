"""The event loop: ``simulate`` one table, ``simulate_batch`` many in parallel.

Event-based, like pooltool and FastFiz. Between events every ball follows its
closed-form trajectory (``motion``). The next event is the earliest of

* a motion transition (sliding -> rolling -> spinning/stationary),
* a ball-ball collision,
* a ball hitting a straight cushion or a rounded jaw,
* a ball entering a pocket.

Candidate times are cached as absolute times: per ball for transitions,
cushions and pockets, per pair for ball-ball. After an event only the
candidates of the balls it touched are recomputed. Ties go to transitions,
then pockets, then ball-ball collisions, then cushions, each in ball order.

The compiled core (``_run``) works on struct-of-arrays state in place and is
shared by ``simulate`` and ``simulate_batch`` so both give bit-identical
results for the same table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from . import motion as mo
from .detect.ball_ball import ball_ball_time
from .detect.ball_cushion import jaw_time, linear_cushion_time
from .detect.ball_pocket import pocket_time
from .params import (P_CUE_END_M, P_CUE_M, P_CUSHION_H, P_E_B, P_E_C, P_F_C, P_M, P_R,
                     BallParams, CueParams, pack_params)
from .resolve import BALL_BALL_MODELS, CUSHION_MODELS, DEFAULT_BALL_BALL, DEFAULT_CUSHION
from .resolve import kiss
from .resolve import strike as strike_model
from .resolve.ball_ball import frictional_inelastic, frictionless_elastic
from .resolve.cushion import han_2005
from .state import POCKETED, ROLLING, SLIDING, SPINNING, STATIONARY, BallState
from .events import EV_BALL_BALL, EV_CUSHION, EV_JAW, EV_POCKET, EV_TRANSITION, EventLog
from .table import Table, get_table


# Layout of the per-table integer statistics.
S_EVENTS, S_FIRST_HIT, S_CUSHION_HITS, S_TRUNCATED, S_LOGGED = range(5)
N_STATS = 5
LOG_WIDTH = 8  # x, y, vx, vy, wx, wy, wz, motion

DEFAULT_MAX_EVENTS = 10_000
DEFAULT_T_MAX = 600.0


@njit(cache=True, inline="always")
def _translating(m: int) -> bool:
    return m == SLIDING or m == ROLLING


@njit(cache=True)
def _snapshot(pos, vel, spin, motion, i, row):
    row[0] = pos[i, 0]
    row[1] = pos[i, 1]
    row[2] = vel[i, 0]
    row[3] = vel[i, 1]
    row[4] = spin[i, 0]
    row[5] = spin[i, 1]
    row[6] = spin[i, 2]
    row[7] = motion[i]


@njit(cache=True, inline="always")
def _reach(ax, ay, bx, by, m, T):
    """Upper bound (m) on how far a ball's centre moves within T seconds of its
    current trajectory. Rolling is straight and decelerating (|b|T - |a|T^2
    exactly); a sliding path may curve and even speed up (|b|T + |a|T^2)."""
    if not _translating(m):
        return 0.0
    if T == np.inf:
        return np.inf
    b = np.sqrt(bx * bx + by * by) * T
    a = np.sqrt(ax * ax + ay * ay) * T * T
    return b - a if m == ROLLING else b + a


@njit(cache=True)
def _refresh_ball(i, t_now, pos, vel, spin, motion, traj, t_ref, t_trans, t_pair, t_cush, cush_kind, cush_idx,
                  t_pocket, pocket_idx, lin, jaws, pockets, params):
    """Recompute every cached candidate time that involves ball i (whose state
    is current: ``t_ref[i] == t_now``). Other balls' trajectories are stored
    relative to their own ``t_ref`` and shifted to ``t_now`` here."""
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
    Ti = t_trans[i] - t_now if _translating(mi) else np.inf
    ax, ay, bx, by, cx, cy = traj[i, 0], traj[i, 1], traj[i, 2], traj[i, 3], traj[i, 4], traj[i, 5]
    for k in range(n):
        if k == i:
            continue
        mk = motion[k]
        lo, hi = min(i, k), max(i, k)
        if mk == POCKETED or not (_translating(mi) or _translating(mk)):
            t_pair[lo, hi] = np.inf
            continue
        Tk = t_trans[k] - t_now if _translating(mk) else np.inf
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
    if not _translating(mi):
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
def _refresh_transition(i, t_now, vel, spin, motion, t_trans, trans_to, params):
    dt, to = mo.next_transition(motion[i], vel, spin, i, params)
    t_trans[i] = t_now + dt
    trans_to[i] = to


@njit(cache=True)
def _continually_touching(pos, vel, i, j):
    """Guard against balls moving together along their line of centres (a
    Newton's cradle), after pooltool 0.6.0's ``resolve_continually_touching``:
    when, after a collision, the radial speeds differ by under 1 cm/s and the
    velocities are aligned, the pair would collide again microseconds later,
    and again, without end. pooltool then moves 10% of the chaser's radial
    momentum to the chased ball, which separates them but *adds* kinetic
    energy; here the chaser only loses that 10% of its radial speed, which
    separates them just the same while energy never grows."""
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


@njit(cache=True)
def _run(pos, vel, spin, motion, pocket, lin, jaws, pockets, params, bb_model, cushion_model,
         strike_ball, strike, max_events, t_max,
         log_time, log_kind, log_ball, log_other, log_state, stats, ball_cushion_hits):
    """Simulate one table in place until every ball rests (or a bound is hit).

    Returns the time of the last event (s). ``stats`` receives the counters
    (``S_*``); the log arrays receive up to their capacity of events.
    """
    n = pos.shape[0]
    R = params[P_R]
    cap = log_time.shape[0]
    stats[S_EVENTS] = 0
    stats[S_FIRST_HIT] = -1
    stats[S_CUSHION_HITS] = 0
    stats[S_TRUNCATED] = 0
    stats[S_LOGGED] = 0
    for i in range(n):
        ball_cushion_hits[i] = 0

    if strike_ball >= 0 and strike[0] > 0.0:
        vx, vy, wx, wy, wz = strike_model.strike_velocity(
            params[P_M], params[P_CUE_M], R, params[P_CUE_END_M],
            strike[0], strike[1], strike[2], strike[3], strike[4])
        vel[strike_ball, 0] = vx
        vel[strike_ball, 1] = vy
        spin[strike_ball, 0] = wx
        spin[strike_ball, 1] = wy
        spin[strike_ball, 2] = wz
        motion[strike_ball] = SLIDING

    traj = np.zeros((n, 6))
    t_ref = np.zeros(n)  # the time each ball's stored state refers to
    t_trans = np.full(n, np.inf)
    trans_to = np.zeros(n, dtype=np.int64)
    t_pair = np.full((n, n), np.inf)
    t_cush = np.full(n, np.inf)
    cush_kind = np.zeros(n, dtype=np.int64)
    cush_idx = np.zeros(n, dtype=np.int64)
    t_pocket = np.full(n, np.inf)
    pocket_idx = np.zeros(n, dtype=np.int64)

    t_now = 0.0
    for i in range(n):
        _refresh_transition(i, t_now, vel, spin, motion, t_trans, trans_to, params)
        a = mo.trajectory(pos, vel, spin, motion[i], i, params)
        for c in range(6):
            traj[i, c] = a[c]
    for i in range(n):
        _refresh_ball(i, t_now, pos, vel, spin, motion, traj, t_ref, t_trans, t_pair, t_cush, cush_kind, cush_idx,
                      t_pocket, pocket_idx, lin, jaws, pockets, params)

    t_last = 0.0
    while True:
        # the earliest candidate; ties: transitions, pockets, ball-ball, cushions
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
        if t_ev == np.inf:
            break
        if t_ev > t_max or stats[S_EVENTS] >= max_events:
            stats[S_TRUNCATED] = 1
            t_end = t_max if t_ev > t_max else t_now
            for i in range(n):
                mo.evolve(pos, vel, spin, motion[i], i, t_end - t_ref[i], params)
                t_ref[i] = t_end
            t_last = t_end
            break

        # Balls move on closed-form trajectories: only the ones this event
        # involves need their state brought up to its time.
        t_now = t_ev
        t_last = t_ev
        mo.evolve(pos, vel, spin, motion[bi], bi, t_now - t_ref[bi], params)
        t_ref[bi] = t_now
        if kind == EV_BALL_BALL:
            mo.evolve(pos, vel, spin, motion[bj], bj, t_now - t_ref[bj], params)
            t_ref[bj] = t_now

        other = -1
        if kind == EV_TRANSITION:
            to = trans_to[bi]
            if to == SPINNING:
                vel[bi, 0] = 0.0
                vel[bi, 1] = 0.0
                spin[bi, 0] = 0.0
                spin[bi, 1] = 0.0
            elif to == STATIONARY:
                vel[bi, 0] = 0.0
                vel[bi, 1] = 0.0
                spin[bi, 0] = 0.0
                spin[bi, 1] = 0.0
                spin[bi, 2] = 0.0
            motion[bi] = to
            other = to
        elif kind == EV_BALL_BALL:
            kiss.kiss_balls(pos, vel, bi, bj, R, _translating(motion[bi]), _translating(motion[bj]))
            if bb_model == 0:
                frictionless_elastic.resolve(pos, vel, spin, bi, bj, R, params[P_E_B])
            else:
                frictional_inelastic.resolve(pos, vel, spin, bi, bj, R, params[P_E_B])
            _continually_touching(pos, vel, bi, bj)
            motion[bi] = SLIDING
            motion[bj] = SLIDING
            other = bj
            if stats[S_FIRST_HIT] < 0 and strike_ball >= 0:
                if bi == strike_ball:
                    stats[S_FIRST_HIT] = bj
                elif bj == strike_ball:
                    stats[S_FIRST_HIT] = bi
        elif kind == EV_CUSHION or kind == EV_JAW:
            s = cush_idx[bi]
            moving = _translating(motion[bi])
            if kind == EV_CUSHION:
                kiss.kiss_line(pos, vel, bi, lin[s], R, moving)
                ln = np.sqrt(lin[s, 4] ** 2 + lin[s, 5] ** 2)
                nx, ny = lin[s, 4] / ln, lin[s, 5] / ln
            else:
                kiss.kiss_circle(pos, vel, bi, jaws[s, 0], jaws[s, 1], R + jaws[s, 2], moving)
                ex, ey = pos[bi, 0] - jaws[s, 0], pos[bi, 1] - jaws[s, 1]
                en = np.sqrt(ex * ex + ey * ey)
                nx, ny = ex / en, ey / en
            han_2005.resolve(vel, spin, bi, nx, ny, R, params[P_M], params[P_CUSHION_H],
                             params[P_E_C], params[P_F_C])
            motion[bi] = SLIDING
            other = s
            stats[S_CUSHION_HITS] += 1
            ball_cushion_hits[bi] += 1
        else:  # EV_POCKET
            p = pocket_idx[bi]
            pos[bi, 0] = pockets[p, 0]
            pos[bi, 1] = pockets[p, 1]
            vel[bi, 0] = 0.0
            vel[bi, 1] = 0.0
            spin[bi, 0] = 0.0
            spin[bi, 1] = 0.0
            spin[bi, 2] = 0.0
            motion[bi] = POCKETED
            pocket[bi] = p
            other = p

        ne = stats[S_EVENTS]
        if ne < cap:
            log_time[ne] = t_now
            log_kind[ne] = kind
            log_ball[ne] = bi
            log_other[ne] = other
            _snapshot(pos, vel, spin, motion, bi, log_state[ne, 0])
            if kind == EV_BALL_BALL:
                _snapshot(pos, vel, spin, motion, bj, log_state[ne, 1])
            stats[S_LOGGED] = ne + 1
        stats[S_EVENTS] = ne + 1

        # new trajectories and candidates for the balls this event changed
        a = mo.trajectory(pos, vel, spin, motion[bi], bi, params)
        for c in range(6):
            traj[bi, c] = a[c]
        _refresh_transition(bi, t_now, vel, spin, motion, t_trans, trans_to, params)
        if kind == EV_BALL_BALL:
            a = mo.trajectory(pos, vel, spin, motion[bj], bj, params)
            for c in range(6):
                traj[bj, c] = a[c]
            _refresh_transition(bj, t_now, vel, spin, motion, t_trans, trans_to, params)
        _refresh_ball(bi, t_now, pos, vel, spin, motion, traj, t_ref, t_trans, t_pair, t_cush, cush_kind, cush_idx,
                      t_pocket, pocket_idx, lin, jaws, pockets, params)
        if kind == EV_BALL_BALL:
            _refresh_ball(bj, t_now, pos, vel, spin, motion, traj, t_ref, t_trans, t_pair, t_cush, cush_kind,
                          cush_idx, t_pocket, pocket_idx, lin, jaws, pockets, params)
    return t_last


@njit(cache=True, parallel=True)
def _run_batch(pos, vel, spin, motion, pocket, lin, jaws, pockets, params, bb_model, cushion_model,
               strike_ball, strikes, max_events, t_max, stats, duration, ball_cushion_hits):
    B = pos.shape[0]
    for b in prange(B):
        log_time = np.empty(0)
        log_kind = np.empty(0, dtype=np.int64)
        log_ball = np.empty(0, dtype=np.int64)
        log_other = np.empty(0, dtype=np.int64)
        log_state = np.empty((0, 2, LOG_WIDTH))
        duration[b] = _run(pos[b], vel[b], spin[b], motion[b], pocket[b], lin, jaws, pockets, params,
                           bb_model, cushion_model, strike_ball[b], strikes[b], max_events, t_max,
                           log_time, log_kind, log_ball, log_other, log_state, stats[b], ball_cushion_hits[b])


# --------------------------------------------------------------------------
# Python API
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Strike:
    """A cue strike on ball ``ball`` (id or row index): cue speed V0 (m/s),
    aiming direction phi (degrees, counter-clockwise from +x), cue elevation
    theta (degrees), tip offsets a (side) and b (top/bottom) in ball radii."""

    ball: str | int
    V0: float
    phi: float
    theta: float = 0.0
    a: float = 0.0
    b: float = 0.0

    def __post_init__(self) -> None:
        for name in ("V0", "phi", "theta", "a", "b"):
            v = getattr(self, name)
            if not isinstance(v, (int, float, np.floating, np.integer)) or not np.isfinite(v):
                raise ValueError(f"strike {name} must be a finite number, got {v!r}")
        if self.V0 < 0:
            raise ValueError(f"strike V0 must be >= 0 m/s, got {self.V0}")
        if not 0.0 <= self.theta < 90.0:
            raise ValueError(f"strike theta must be in [0, 90) degrees, got {self.theta}")
        if self.a * self.a + self.b * self.b >= 1.0:
            raise ValueError(f"strike tip offset (a, b) = ({self.a}, {self.b}) must lie inside the ball (a^2 + b^2 < 1)")

    def as_array(self) -> np.ndarray:
        return np.array([self.V0, self.phi, self.theta, self.a, self.b], dtype=np.float64)


@dataclass(frozen=True)
class Models:
    """Collision models by name (see ``cuelearn.physics.resolve``)."""

    ball_ball: str = DEFAULT_BALL_BALL
    cushion: str = DEFAULT_CUSHION

    def __post_init__(self) -> None:
        if self.ball_ball not in BALL_BALL_MODELS:
            raise ValueError(f"unknown ball-ball model {self.ball_ball!r}; known: {', '.join(BALL_BALL_MODELS)}")
        if self.cushion not in CUSHION_MODELS:
            raise ValueError(f"unknown cushion model {self.cushion!r}; known: {', '.join(CUSHION_MODELS)}")

    @property
    def codes(self) -> tuple[int, int]:
        return BALL_BALL_MODELS[self.ball_ball], CUSHION_MODELS[self.cushion]


@dataclass
class ShotResult:
    """Outcome of one simulated shot.

    state: final ball state. events: the event log (None if not recorded).
    n_events: collisions, transitions and pocketings (the strike is not an
    event). duration: time of the last event (s). first_hit: row of the first
    ball the struck ball touched (-1 if none). cushion_hits: cushion and jaw
    contacts of all balls; ball_cushion_hits: per ball. truncated: the shot hit
    ``max_events`` or ``t_max`` before every ball came to rest.
    """

    state: BallState
    events: "EventLog | None"
    n_events: int
    duration: float
    first_hit: int
    cushion_hits: int
    ball_cushion_hits: np.ndarray
    truncated: bool
    table: Table

    @property
    def first_hit_id(self) -> str | None:
        return None if self.first_hit < 0 else self.state.ids[self.first_hit]

    @property
    def potted(self) -> dict[str, str]:
        """Ball id -> pocket id for every ball that went into a pocket on this shot
        or before it."""
        return {bid: self.table.pocket_ids[p] for bid, p in zip(self.state.ids, self.state.pocket) if p >= 0}


def _resolve_table(table: Table | str) -> Table:
    return get_table(table) if isinstance(table, str) else table


def _strike_row(state: BallState, strike: Strike | None) -> tuple[int, np.ndarray]:
    if strike is None:
        return -1, np.zeros(5)
    idx = strike.ball if isinstance(strike.ball, (int, np.integer)) else state.index(strike.ball)
    if not 0 <= idx < state.n:
        raise ValueError(f"strike ball index {idx} out of range for {state.n} balls")
    if state.motion.reshape(-1, state.n)[..., idx].max() == POCKETED:
        raise ValueError(f"cannot strike ball {state.ids[idx]!r}: it is in a pocket")
    return int(idx), strike.as_array()


def validate_state(table: Table, state: BallState, params: BallParams = BallParams()) -> None:
    """Raise ValueError (one clear sentence) for non-finite numbers, balls off
    the cloth or overlapping balls. Pocketed balls are not checked."""
    R = params.R
    for name in ("pos", "vel", "spin"):
        arr = getattr(state, name)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"ball {name} contains NaN or infinite values")
    on = state.motion != POCKETED
    pos = state.pos
    for i in np.flatnonzero(on):
        x, y = pos[i]
        if not table.on_cloth(float(x), float(y), R):
            raise ValueError(f"ball {state.ids[i]!r} at ({x:.4f}, {y:.4f}) m is off the cloth of {table.name}")
    idx = np.flatnonzero(on)
    if idx.size > 1:
        d = pos[idx, None, :] - pos[None, idx, :]
        dist = np.sqrt((d ** 2).sum(-1))
        np.fill_diagonal(dist, np.inf)
        a, b = np.unravel_index(np.argmin(dist), dist.shape)
        if dist[a, b] < 2 * R - 1e-9:
            raise ValueError(f"balls {state.ids[idx[a]]!r} and {state.ids[idx[b]]!r} overlap "
                             f"(centres {dist[a, b]:.4f} m apart, less than 2R = {2 * R:.4f} m)")


def simulate(table: Table | str, state: BallState, strike: Strike | None = None, *,
             models: Models = Models(), params: BallParams = BallParams(), cue: CueParams = CueParams(),
             max_events: int = DEFAULT_MAX_EVENTS, t_max: float = DEFAULT_T_MAX,
             record: bool = True, validate: bool = True) -> ShotResult:
    """Simulate one shot on ``table`` from ``state`` (not modified).

    Returns the final state, the event log (when ``record``) and the shot's
    statistics. ``max_events`` and ``t_max`` (s) bound the work; a shot that
    reaches either is reported as truncated.
    """
    table = _resolve_table(table)
    if validate:
        validate_state(table, state, params)
    s = state.copy()
    strike_ball, strike_arr = _strike_row(s, strike)
    bb, cu = models.codes
    p = pack_params(params, table.cushion_height, cue)
    cap = max_events if record else 0
    log_time = np.empty(cap)
    log_kind = np.empty(cap, dtype=np.int64)
    log_ball = np.empty(cap, dtype=np.int64)
    log_other = np.empty(cap, dtype=np.int64)
    log_state = np.empty((cap, 2, LOG_WIDTH))
    stats = np.zeros(N_STATS, dtype=np.int64)
    hits = np.zeros(s.n, dtype=np.int64)
    initial = None
    if record:
        # the state right after the strike is where the log starts
        initial = s.copy()
        if strike_ball >= 0 and strike_arr[0] > 0:
            vx, vy, wx, wy, wz = strike_model.strike_velocity(
                params.m, cue.M, params.R, cue.end_mass, *strike_arr)
            initial.vel[strike_ball] = (vx, vy)
            initial.spin[strike_ball] = (wx, wy, wz)
            initial.motion[strike_ball] = SLIDING
    duration = _run(s.pos, s.vel, s.spin, s.motion, s.pocket, table.linear, table.circular, table.pockets, p,
                    bb, cu, strike_ball, strike_arr, int(max_events), float(t_max),
                    log_time, log_kind, log_ball, log_other, log_state, stats, hits)
    events = None
    if record:
        k = int(stats[S_LOGGED])
        events = EventLog(initial, log_time[:k].copy(), log_kind[:k].copy(), log_ball[:k].copy(),
                          log_other[:k].copy(), log_state[:k].copy(), p, table)
    return ShotResult(s, events, int(stats[S_EVENTS]), float(duration), int(stats[S_FIRST_HIT]),
                      int(stats[S_CUSHION_HITS]), hits, bool(stats[S_TRUNCATED]), table)


@dataclass
class BatchResult:
    """Outcomes of ``simulate_batch``: the final states stacked on a leading
    table axis, and per-table statistics as arrays (see ``ShotResult``)."""

    state: BallState
    n_events: np.ndarray
    duration: np.ndarray
    first_hit: np.ndarray
    cushion_hits: np.ndarray
    ball_cushion_hits: np.ndarray
    truncated: np.ndarray
    table: Table

    def __len__(self) -> int:
        return self.n_events.shape[0]

    def result(self, b: int) -> ShotResult:
        """Table ``b`` as a ``ShotResult`` (without an event log)."""
        st = self.state
        s = BallState(st.ids, st.pos[b].copy(), st.vel[b].copy(), st.spin[b].copy(), st.motion[b].copy(),
                      st.pocket[b].copy())
        return ShotResult(s, None, int(self.n_events[b]), float(self.duration[b]), int(self.first_hit[b]),
                          int(self.cushion_hits[b]), self.ball_cushion_hits[b].copy(), bool(self.truncated[b]),
                          self.table)


def simulate_batch(table: Table | str, states: BallState, strikes: np.ndarray | None = None,
                   strike_ball: int | np.ndarray = -1, *, models: Models = Models(),
                   params: BallParams = BallParams(), cue: CueParams = CueParams(),
                   max_events: int = DEFAULT_MAX_EVENTS, t_max: float = DEFAULT_T_MAX,
                   validate: bool = True) -> BatchResult:
    """Simulate B independent tables in one call, in parallel over tables.

    ``states`` holds (B, n, ...) arrays (all tables share ids and ball count;
    pad with pocketed balls). ``strikes`` is (B, 5): V0, phi, theta, a, b per
    table (rows with V0 = 0 strike nothing); ``strike_ball`` the struck row,
    one for all or one per table (-1: none). Each table's result is
    bit-identical to ``simulate`` on it.
    """
    table = _resolve_table(table)
    pos = np.array(states.pos, dtype=np.float64, copy=True)
    if pos.ndim != 3:
        raise ValueError("simulate_batch needs states with a leading table axis: pos of shape (B, n, 2)")
    B, n = pos.shape[:2]
    vel = np.array(states.vel, dtype=np.float64, copy=True)
    spin = np.array(states.spin, dtype=np.float64, copy=True)
    motion = np.array(states.motion, dtype=np.int64, copy=True)
    pocket = np.array(states.pocket, dtype=np.int64, copy=True)
    if np.ndim(strike_ball) == 0:
        sb = np.full(B, strike_ball, dtype=np.int64)
    else:
        sb = np.broadcast_to(np.asarray(strike_ball, dtype=np.int64), (B,)).copy()
    if strikes is None:
        strikes = np.zeros((B, 5))
        sb[:] = -1
    strikes = np.ascontiguousarray(strikes, dtype=np.float64).reshape(B, 5)
    if validate:
        if not np.all(np.isfinite(strikes)):
            raise ValueError("strikes contain NaN or infinite values")
        if np.any(strikes[:, 0] < 0):
            raise ValueError("strike V0 must be >= 0 m/s")
        if np.any((sb < -1) | (sb >= n)):
            raise ValueError("strike_ball out of range")
        for b in range(B):
            validate_state(table, BallState(states.ids, pos[b], vel[b], spin[b], motion[b], pocket[b]), params)
    bb, cu = models.codes
    p = pack_params(params, table.cushion_height, cue)
    stats = np.zeros((B, N_STATS), dtype=np.int64)
    duration = np.zeros(B)
    hits = np.zeros((B, n), dtype=np.int64)
    _run_batch(pos, vel, spin, motion, pocket, table.linear, table.circular, table.pockets, p, bb, cu,
               sb, strikes, int(max_events), float(t_max), stats, duration, hits)
    out = BallState(states.ids, pos, vel, spin, motion, pocket)
    return BatchResult(out, stats[:, S_EVENTS].copy(), duration, stats[:, S_FIRST_HIT].copy(),
                       stats[:, S_CUSHION_HITS].copy(), hits, stats[:, S_TRUNCATED].astype(bool), table)
