"""A drill's intent in the planner: which pots it may try, and how an outcome is scored.

``TableIntents`` holds one ``ShotIntent`` (or None) per table of a batch.
With an intent the planner's candidates are the called ball into the called
pocket only (no safeties, banks or kicks), searched wider (``INTENT_POWERS``
cue speeds, the spin options at ``INTENT_TIP_SCALES`` tip offsets), and a simulated outcome is scored
by the drill's demand instead of the game's points and the next shot's
position (``value``):

    10 if the shot meets the demand (the ball in the pocket, the cushion rule,
       no scratch unless allowed, the cue ball in the zone)
    + 2 if the ball went in the called pocket
    + 3 (1 - min(gap / 0.5 m, 1)) when it did, gap the cue ball's distance to the zone

so that among shots that miss the demand the planner still prefers the one
that pots and ends nearest the zone (the spin stage expands those, and the
noise samples' means stay graded). Points, not probabilities: the noise
rounds average them.
"""

from __future__ import annotations

import numpy as np

from ...physics import POCKETED
from ..interface import ShotIntent
from .shots import _P

__all__ = ["TableIntents", "SUCCESS_POINTS", "INTENT_POWERS", "INTENT_TIP_SCALES"]

# a drill's shot has one pot to play, so the search is widened: cue speeds per pot (at least), and the
# spin options at these multiples of ``spin_tip`` (draw, follow, side and their mixes)
INTENT_POWERS = 12
INTENT_TIP_SCALES = (0.5, 1.0, 1.6)

SUCCESS_POINTS = 10.0   # a shot that meets the drill's demand
POCKET_POINTS = 2.0     # the called ball in the called pocket
NEAR_POINTS = 3.0       # ... and the cue ball at the zone (falling to 0 at GAP_SCALE_M away)
GAP_SCALE_M = 0.5


class TableIntents:
    """The intents of a batch of T tables (None: that table plays its own game)."""

    def __init__(self, intents, T: int):
        if intents is None:
            intents = [None] * T
        intents = list(intents)
        if len(intents) != T:
            raise ValueError(f"one intent (or None) per table: {T} tables, {len(intents)} intents")
        for it in intents:
            if it is not None and not isinstance(it, ShotIntent):
                raise ValueError(f"an intent must be a ShotIntent or None, got {type(it).__name__}")
        self.items = intents
        self.has = np.array([it is not None for it in intents], dtype=bool)
        self.ball = np.array([it.ball if it else -1 for it in intents], dtype=np.int64)
        self.pocket = np.array([it.pocket if it else -1 for it in intents], dtype=np.int64)

    @property
    def any(self) -> bool:
        return bool(self.has.any())

    def allowed(self, t: int, n_reds: int) -> np.ndarray | None:
        """Flat indices (red * 6 + pocket) of the pots table ``t`` may try; None: any."""
        if not self.has[t]:
            return None
        if not 0 <= self.ball[t] < n_reds:
            raise ValueError(f"the intent's ball {self.ball[t]} is not a red row 0..{n_reds - 1}")
        return np.array([self.ball[t] * 6 + self.pocket[t]])

    def value(self, tab: np.ndarray, r, pos0: np.ndarray) -> np.ndarray:
        """The score (module docstring) of simulated outcomes ``r`` (a batch
        result) of rows on tables ``tab`` (n,); ``pos0`` (T, 16, 2) the balls
        before the shot (white first). Rows of tables without an intent: 0."""
        n = tab.shape[0]
        out = np.zeros(n)
        rows = np.flatnonzero(self.has[tab])
        if rows.size == 0:
            return out
        motion, pocket, pos = r.state.motion, r.state.pocket, r.state.pos
        cush = np.asarray(r.ball_cushion_hits)[:, 0]
        for i in rows:
            t = int(tab[i])
            it = self.items[t]
            k = 1 + it.ball
            in_pocket = motion[i, k] == POCKETED and pocket[i, k] == it.pocket
            white = motion[i, 0] == POCKETED
            ok = in_pocket and (not white or (it.scratch_ok and it.zone is None))
            if it.cue_cushions == "none":
                ok = ok and cush[i] == 0
            elif it.cue_cushions == "required":
                ok = ok and cush[i] > 0
            elif it.cue_cushions == "at_most_one":
                ok = ok and cush[i] <= 1
            gap = 0.0
            z = it.zone
            if z is not None:
                if white:
                    gap = GAP_SCALE_M
                elif z.kind == "touch":
                    j = 1 + z.ball
                    moved = motion[i, j] == POCKETED or float(np.hypot(*(pos[i, j] - pos0[t, j]))) > 1e-6
                    gap = 0.0 if moved else max(float(np.hypot(*(pos[i, 0] - pos0[t, j]))) - 2 * _P.R, 1e-3)
                else:
                    gap = float(z.gap(pos[i, 0][None])[0])
                ok = ok and gap <= 0.0
            out[i] = SUCCESS_POINTS * ok + (POCKET_POINTS + NEAR_POINTS * (1 - min(gap / GAP_SCALE_M, 1.0))) * in_pocket
        return out
