"""The person's own execution error in ``cuelearn play`` (issue 23, item 3).

Off by default. With ``new_game``'s ``human_error`` set to a level (the aim
spread of ``agents.human_error.HumanError.from_skill``, degrees), every shot
the person plays is perturbed by that model before the physics plays it,
as a player's stroke is: the spreads grow with the shot's distance, cut,
speed, bridge and side. The shot the person aimed (``aimed``) and the shot
played are both kept in the frame's record, so a replay plays exactly what
was played, bit for bit, and a rating is compared like with like.

The error is drawn from a generator of its own, seeded from the frame's
seed (``HUMAN_ERROR_STREAM``), apart from the AI's: the same seed and the
same aimed shots give the same played shots, and the generator's state is
saved with the frame in progress, so a resumed frame goes on drawing where
it stopped.

What makes a shot hard is read from the aim, as the person sees it: the
first ball the white would meet along ``angle`` (centres two radii apart,
the page's aiming line), the pocket nearest the line that ball leaves on,
the cushions near the white, a ball just behind it
(``HumanError``'s ``ShotContext.from_table``). A shot at no ball is sighted
along its line to the cushion (d2 = 0, no cut).
"""

from __future__ import annotations

import math

import numpy as np

from ..agents.human_error import HumanError, ShotContext

__all__ = ["PersonError", "HUMAN_ERROR_STREAM", "shot_context"]

HUMAN_ERROR_STREAM = 0x4855_4D41  # "HUMA": the person's error generator, apart from the AI's of the same seed


def _first_ball(white: np.ndarray, others: np.ndarray, angle: float, R: float):
    """(distance the white travels, index in ``others``) of the first ball met along ``angle``, or None."""
    d = np.array([math.cos(angle), math.sin(angle)])
    best, hit = math.inf, None
    for k, p in enumerate(others):
        rel = p - white
        proj = float(rel @ d)
        if proj <= 0:
            continue
        perp2 = float(rel @ rel) - proj * proj
        if perp2 >= (2 * R) ** 2:
            continue
        s = proj - math.sqrt((2 * R) ** 2 - perp2)
        if 0 <= s < best:
            best, hit = s, k
    return None if hit is None else (best, hit)


def shot_context(table, white_xy, others_xy, angle: float, R: float) -> ShotContext:
    """What makes the shot along ``angle`` (radians) hard for a person (module docstring)."""
    white = np.asarray(white_xy, dtype=np.float64)
    others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
    phi = math.degrees(angle)
    met = _first_ball(white, others, angle, R)
    if met is not None:
        s, k = met
        obj = others[k]
        ghost = white + s * np.array([math.cos(angle), math.sin(angle)])
        leave = (obj - ghost) / max(float(np.linalg.norm(obj - ghost)), 1e-12)
        to_p = table.pockets[:, :2] - obj
        cos = (to_p @ leave) / np.maximum(np.linalg.norm(to_p, axis=1), 1e-12)
        pocket = table.pockets[int(np.argmax(cos)), :2]
        rest = np.delete(others, k, axis=0)
        return ShotContext.from_table(table, white[None], obj[None], pocket[None], rest, phi_deg=[phi], R=R)
    d = np.array([math.cos(angle), math.sin(angle)])
    walls = []
    for lo, hi, c, v in ((R, table.width - R, white[0], d[0]), (R, table.length - R, white[1], d[1])):
        if v > 1e-12:
            walls.append((hi - c) / v)
        elif v < -1e-12:
            walls.append((lo - c) / v)
    d1 = max(min(walls) if walls else 0.0, 0.0)
    x, y = white
    rail = min(x, table.width - x, y, table.length - y) < 3 * R
    return ShotContext.of(d1, 0.0, 0.0, rail_bridge=rail)


class PersonError:
    """The person's execution error at ``level`` (degrees of aim spread, ``HumanError.from_skill``),
    drawn from a generator seeded from ``seed`` (module docstring)."""

    def __init__(self, level: float, seed: int | None, max_speed: float) -> None:
        self.level = float(level)
        self.model = HumanError.from_skill(self.level, max_speed=max_speed)
        self.rng = np.random.default_rng([HUMAN_ERROR_STREAM, seed] if seed is not None else None)

    def apply(self, table, white_xy, others_xy, R: float, power: float, angle: float, a: float, b: float,
              theta: float) -> dict[str, float]:
        """The shot played for the aimed one: ``{"power", "angle", "a", "b", "theta"}``. The tip
        offsets and the elevation are perturbed only on a shot that sets one of them (a centre-ball
        shot stays one, as the planner's noise does)."""
        ctx = shot_context(table, white_xy, others_xy, angle, R)
        spin = a != 0.0 or b != 0.0 or theta != 0.0
        if spin:
            p, ang, th, ta, tb = self.model.perturb(self.rng, ctx, [power], [angle], [theta], [a], [b])
            return {"power": float(p[0]), "angle": float(ang[0]), "a": float(ta[0]), "b": float(tb[0]),
                    "theta": float(th[0])}
        p, ang, *_ = self.model.perturb(self.rng, ctx, [power], [angle])
        return {"power": float(p[0]), "angle": float(ang[0]), "a": 0.0, "b": 0.0, "theta": 0.0}

    @property
    def state(self) -> dict:
        return self.rng.bit_generator.state

    @state.setter
    def state(self, value: dict) -> None:
        self.rng.bit_generator.state = value
