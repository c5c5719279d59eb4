"""The paper's scoring and the rules that put balls back on the table.

Scoring per turn (Angelov, section 2.2), exactly:

* +10 for each red potted;
* +0.5 when the white's first contact is a red and nothing is potted
  (no red and not the white);
* -8 when the white is potted. Reds potted on the same shot still count and
  stay off the table, so a red and the white potted together score +2.

After the shot (:func:`settle`), before the next one:

* every ball on the table is stopped where it lies (velocities and spins set
  to zero; the simulator already stops them unless the shot was truncated);
* a ball that came to rest in a pocket mouth, outside the cloth rectangle
  (the only place the physics can leave a ball that the next shot's state
  check rejects), is moved to the nearest free spot on the cloth: its position
  clamped ``CUSHION_MARGIN`` inside the cushion lines, then, if taken, the
  nearest free point found by :func:`~cuelearn.game.layout.nearest_free_spot`;
  likewise a ball that overlaps one already settled (possible only after a
  truncated shot). Reds are settled first, in id order, then the white;
* a potted white goes back to its starting place in this game's layout, or
  the nearest free spot to it when a ball is there.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit

from ..physics import POCKETED, STATIONARY, BallState, Table
from .layout import PLACE_GAP, RED_IDS, WHITE, nearest_free_spot

__all__ = ["RED_POTTED", "RED_HIT", "WHITE_POTTED", "score_turn", "newly_potted", "settle"]

RED_POTTED = 10.0    # per red potted
RED_HIT = 0.5        # first contact a red, nothing potted
WHITE_POTTED = -8.0  # the white potted


def score_turn(reds_potted: int, white_potted: bool, hit_red: bool) -> float:
    """The paper's reward for one turn.

    reds_potted: reds potted on this shot. white_potted: the white went in.
    hit_red: the white's first contact was a red.
    """
    if reds_potted < 0:
        raise ValueError(f"reds_potted must be >= 0, got {reds_potted}")
    reward = RED_POTTED * reds_potted
    if white_potted:
        reward += WHITE_POTTED
    elif reds_potted == 0 and hit_red:
        reward += RED_HIT
    return float(reward)


def newly_potted(before: BallState, after: BallState) -> list[int]:
    """Rows of the balls that were on the table in ``before`` and are potted in ``after``."""
    # plain lists: numpy on 16 elements costs more than the loop
    return [k for k, (b, a) in enumerate(zip(before.motion.tolist(), after.motion.tolist()))
            if a == POCKETED and b != POCKETED]


@njit(cache=True)
def _stop_and_check(pos, vel, spin, motion, R, width, length) -> bool:
    """Stop the balls on the table in place (zero velocity and spin,
    STATIONARY); True if all of them lie on the cloth and no two overlap
    (centres closer than 2R - 1e-9 m, the physics' own tolerance)."""
    n = pos.shape[0]
    fine = True
    for i in range(n):
        if motion[i] == POCKETED:
            continue
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0
        spin[i, 0] = 0.0
        spin[i, 1] = 0.0
        spin[i, 2] = 0.0
        motion[i] = STATIONARY
        x, y = pos[i, 0], pos[i, 1]
        if not (R <= x <= width - R and R <= y <= length - R):
            fine = False
    if fine:
        lim = (2.0 * R - 1e-9) ** 2
        for i in range(n):
            if motion[i] == POCKETED:
                continue
            for j in range(i + 1, n):
                if motion[j] == POCKETED:
                    continue
                dx = pos[i, 0] - pos[j, 0]
                dy = pos[i, 1] - pos[j, 1]
                if dx * dx + dy * dy < lim:
                    return False
    return fine


@lru_cache(maxsize=8)
def _order(ids: tuple[str, ...]) -> tuple[int, list[int]]:
    """The white's row, and the rows in settling order: reds in id order, then the white."""
    w = ids.index(WHITE)
    return w, [ids.index(r) for r in RED_IDS if r in ids] + [w]


def _free(table: Table, xy, others: np.ndarray, R: float) -> bool:
    """(x, y) is on the cloth and at least 2R + PLACE_GAP from every ball of ``others``."""
    x, y = float(xy[0]), float(xy[1])
    if not table.on_cloth(x, y, R):
        return False
    return not (len(others) and np.any(((others - (x, y)) ** 2).sum(1) < (2 * R + PLACE_GAP) ** 2))


def settle(table: Table, state: BallState, white_start: tuple[float, float], R: float
           ) -> tuple[BallState, dict[str, tuple[float, float]]]:
    """The state the next shot starts from (rules in the module docstring).

    Returns the new state (16 balls, ``BALL_IDS`` order; potted reds stay
    ``POCKETED``) and ``moved``: id -> new (x, y) m of each ball the rules put
    somewhere other than where the physics left it (the respotted white
    included).
    """
    s = state.copy()
    # stop every ball on the table and check, in one compiled pass, whether any
    # lies off the cloth or overlaps another (almost never: see the fast path)
    fine = _stop_and_check(s.pos, s.vel, s.spin, s.motion, R, table.width, table.length)
    on = s.motion != POCKETED
    moved: dict[str, tuple[float, float]] = {}
    ids = s.ids
    w, order = _order(ids)
    # Fast path (almost every shot): all balls on the table lie on the cloth
    # and none overlap, so only a potted white needs placing. The loop below
    # would keep every such ball where it is, so skipping it changes nothing.
    if fine:
        if on[w]:
            return s, moved
        settled = [k for k in order if k != w and on[k]]
        order = [w]
    else:
        settled = []
    for k in order:
        if k == w and s.motion[w] == POCKETED:
            target = white_start
        elif s.motion[k] == POCKETED:
            continue
        else:
            x, y = float(s.pos[k, 0]), float(s.pos[k, 1])
            others = s.pos[settled]
            overlap = len(settled) and np.any(((others - (x, y)) ** 2).sum(1) < (2 * R - 1e-9) ** 2)
            if table.on_cloth(x, y, R) and not overlap:
                settled.append(k)
                continue
            target = (x, y)
        others = s.pos[settled]
        if k == w and s.motion[w] == POCKETED and _free(table, target, others, R):
            # the starting place itself, exactly (it may sit nearer a cushion
            # than the margin nearest_free_spot keeps)
            spot = (float(target[0]), float(target[1]))
        else:
            spot = nearest_free_spot(table, target, others, R)
        s.pos[k] = spot
        s.motion[k] = STATIONARY
        s.pocket[k] = -1
        moved[ids[k]] = spot
        settled.append(k)
    return s, moved
