"""Behavioural tests for bugs planted in the players that the rest of the
suite missed (issue 19, "Tests that miss planted bugs").

Each test names the mutation it catches, planted once by hand in the source
to see it fail, then reverted.

**The throw correction in ``Planner.plan``** (``shots = self.refine(base,
shots, cfg.refine_iters)`` replaced by ``refine(..., 0)``, which keeps the
raw ghost-ball angle at the simulated window's middle, or by no refine call
at all, which keeps the geometry's ghost-ball angle ``C_PHI``). It does not
change what the noiseless planner pots: on 400 random one-red layouts (white
0.08-0.4 m and 0.5-1.5 m from the red) the noiseless planner potted 99.5%
and 99.25% with the correction and 99.5% / 99.25% and 99.25% / 99.0%
without it. The raw angle's error in the red's direction (measured on 1358
candidate rows of 111 constructed cuts: median 0.6-1.2 deg, at most 3.2 deg,
largest for a close white that still slides at contact, smallest for thin
cuts) is inside the pocket's acceptance window (median half-width 1.8-12
deg) on nearly every row, and the rows where it is not are dropped by the
window check at the end of ``refine``, so another speed or pocket is played.
That is why no catching "thin cut" was found. What the correction buys is
that the red is sent down the *middle* of its window, so an aiming error
either way is tolerated alike: that is what
``test_the_noiseless_planners_cue_angle_sits_in_the_middle_of_its_potting_range``
checks, in the physics, without the planner's internals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cuelearn.agents.planner import PlannerConfig, PlannerPlayer
from cuelearn.encodings import balls_from_state
from cuelearn.game.layout import Layout
from cuelearn.physics import BallState, get_table, simulate_batch

TABLE = get_table("pool-7ft")
R = 0.028575
W, L = TABLE.width, TABLE.length
MAX_SPEED = 6.0  # m/s at power 1, PlannerConfig's default


def balls_of(layout: Layout):
    return balls_from_state(layout.to_state(), TABLE)


def one_red_layouts(n: int, white_min: float, white_max: float, seed: int) -> list[Layout]:
    """n layouts of one red anywhere on the cloth and the white ``white_min``
    to ``white_max`` m from it in a random direction (both 1 cm off the rails)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        red = rng.uniform([R + 0.01, R + 0.01], [W - R - 0.01, L - R - 0.01])
        a, d = rng.uniform(0, 2 * math.pi), rng.uniform(white_min, white_max)
        white = red + d * np.array([math.cos(a), math.sin(a)])
        if R + 0.01 < white[0] < W - R - 0.01 and R + 0.01 < white[1] < L - R - 0.01:
            out.append(Layout("pool-7ft", {"white": tuple(white), "r1": tuple(red)}))
    return out


def pots_into(layouts, power, angle, pocket) -> np.ndarray:
    """(n,) bool: the white struck in its centre at ``power`` (0-1) and
    ``angle`` (rad) pots the red of each two-ball layout into ``pocket`` and
    the white stays on the table (the physics, full table)."""
    pos = np.array([[lay.balls["white"], lay.balls["r1"]] for lay in layouts], dtype=np.float64)
    n = pos.shape[0]
    st = BallState(("cue", "1"), pos, np.zeros_like(pos), np.zeros((n, 2, 3)), np.zeros((n, 2), np.int64),
                   np.full((n, 2), -1, np.int64))
    strikes = np.zeros((n, 5))
    strikes[:, 0] = power * MAX_SPEED
    strikes[:, 1] = np.degrees(angle) % 360.0
    r = simulate_batch(TABLE, st, strikes, 0)
    return (r.state.pocket[:, 1] == pocket) & (r.state.pocket[:, 0] < 0)


def potting_range_offsets(layouts, plan, span_deg=4.0, grid=81, steps=7):
    """For each layout, where its planned cue angle lies in the run of cue
    angles (same power) that pot its red into the planned pocket: (n,) offset
    of the planned angle from the run's middle in units of the run's
    half-width (0: the middle, 1: an edge); NaN where the planned shot does
    not pot, is not a direct pot, or the run reaches +-``span_deg``.
    A grid of ``grid`` angles, then ``steps`` bisection steps on each edge
    (resolution 8 deg / 80 / 2^7 = 0.0008 deg)."""
    n = len(layouts)
    off = np.radians(np.linspace(-span_deg, span_deg, grid))
    c = grid // 2
    rep = [lay for lay in layouts for _ in range(grid)]
    ok = pots_into(rep, np.repeat(plan.power, grid), (plan.angle[:, None] + off[None, :]).reshape(-1),
                   np.repeat(plan.pocket, grid)).reshape(n, grid)
    valid = ok[:, c] & (plan.kind == 0)
    inside = np.zeros((n, 2))   # last potting offset found, low and high side
    outside = np.zeros((n, 2))  # first failing one
    for i in range(n):
        lo = c
        while lo > 0 and ok[i, lo - 1]:
            lo -= 1
        hi = c
        while hi < grid - 1 and ok[i, hi + 1]:
            hi += 1
        if lo == 0 or hi == grid - 1:
            valid[i] = False
            continue
        inside[i] = off[lo], off[hi]
        outside[i] = off[lo - 1], off[hi + 1]
    for _ in range(steps):
        mid = 0.5 * (inside + outside)
        hit = pots_into(layouts + layouts, np.concatenate([plan.power] * 2),
                        np.concatenate([plan.angle + mid[:, 0], plan.angle + mid[:, 1]]),
                        np.concatenate([plan.pocket] * 2)).reshape(2, n).T
        inside = np.where(hit, mid, inside)
        outside = np.where(hit, outside, mid)
    lo_edge, hi_edge = 0.5 * (inside[:, 0] + outside[:, 0]), 0.5 * (inside[:, 1] + outside[:, 1])
    half = np.where(valid, 0.5 * (hi_edge - lo_edge), 1.0)
    return np.where(valid, -0.5 * (lo_edge + hi_edge) / half, np.nan)


def test_the_noiseless_planners_cue_angle_sits_in_the_middle_of_its_potting_range():
    """Catches the throw correction skipped in ``Planner.plan`` (module docstring).

    150 one-red layouts with the white 0.08-0.35 m from the red (it still
    slides at contact: the most throw). For each, the run of cue angles at
    the planned power that pot the red into the planned pocket is found in
    the physics, and the planned angle's offset from the run's middle in
    half-widths. Measured on these layouts (123 of 150 give a bounded run):
    with the correction 11% of the offsets exceed half the half-width,
    median 0.15; with ``refine(..., 0)`` in plan() 29%, median 0.38; with no
    refine call there 37%, median 0.38 (seeds 3 and 5, 100 and 200 other
    layouts: 10-13% corrected, 31-38% not). Bounds: 20% (the binomial 95%
    interval of 11% of 123 is 6-18%; of 29% of 119 it is 21-38%) and a
    median of 0.25 (halfway between 0.15 and 0.38); either one failing
    fails the test.
    """
    layouts = one_red_layouts(150, 0.08, 0.35, seed=11)
    player = PlannerPlayer(PlannerConfig(rank=0.0))
    plan = player.plan([balls_of(lay) for lay in layouts], np.random.default_rng(0))
    rel = np.abs(potting_range_offsets(layouts, plan))
    rel = rel[np.isfinite(rel)]
    assert rel.size >= 110, f"only {rel.size} of 150 planned shots pot with a bounded run of potting angles"
    far = float(np.mean(rel > 0.5))
    assert far < 0.20, f"{far:.0%} of the planned angles lie beyond half the half-width of their potting run"
    assert float(np.median(rel)) < 0.25, f"median offset {np.median(rel):.2f} half-widths from the middle"
