"""The paper's simple expert system (section 2.1.2): a shot that sends the
white straight at a red ball that is on the table.

Choice of red: every red on the table is a candidate; the white is aimed at
its centre (a full-ball hit), so the white's centre travels along the line
from its own centre to the point ``C = red - 2R u`` where it touches the red
(u the unit vector white -> red). The path is *clear* when the disc of
radius R swept along that segment touches no other ball: every other ball
on the table has its centre at least 2R (plus ``clearance``) from the
segment [white, C]. The expert takes the first red with a clear path in its
order, and when every path is blocked the first red anyway (the white then
meets a red on the way, which scores the same +0.5 in this game, where every
object ball is red). The order (``choice``):

* ``"first"`` (default): by number, r1 before r2 ... -- the expert keeps to
  one red until it is potted or blocked;
* ``"nearest"``: by distance from the white (ties by number).

Why "first" by default: the expert's shots are training targets, and a
network learns a rule that keeps to one red far sooner than one that jumps
to whichever red is nearest. Measured (docs/players.md): the paper's network
imitating the expert on random 15-red layouts, one sample per step, has a
median angle error of 16 deg after 20,000 samples with "first" and 65 deg
(no better than constant output) with "nearest". As players the two are
close (mean reward per shot 1.5 and 1.7 at rank 5 on random layouts).

Power from distance: the white leaves the cue at v0 = 2 V0 / (1 + m/M)
(instantaneous-point strike, centre hit), slides with friction u_s g until it
rolls at 5/7 v0, then rolls with resistance u_r g. The expert picks the v0
with which the white reaches C at ``arrive_speed`` (default 1 m/s), found by
bisection on that closed-form motion, and plays power = V0 / max_speed
(clipped to [min_power, 1]).

The expert works on ball positions in metres (``Balls``), taken from the
game state (``balls_from_state``), from the env's ``tuples`` or
``positions`` observations (``balls_from_observation``) or from an env info
dict that carries the balls (``balls_from_info``), and writes its shot in the
env's action encoding (``Expert.action``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .actions import encode_shots

__all__ = ["Balls", "ExpertShot", "Expert", "balls_from_state", "balls_from_observation", "balls_from_info",
           "N_REDS", "RED_IDS", "swept_disc_clear"]

N_REDS = 15
CHOICES = ("first", "nearest")
RED_IDS: tuple[str, ...] = tuple(f"r{i}" for i in range(1, N_REDS + 1))

# pooltool 0.6.0 defaults (cuelearn.physics.params), repeated so this module
# stays cheap to import; Expert takes its own values.
_R = 0.028575
_M_BALL = 0.170097
_M_CUE = 0.567
_U_S = 0.2
_U_R = 0.01
_G = 9.81


@dataclass(frozen=True)
class Balls:
    """Ball positions on one table, metres in the table frame.

    white: (2,). reds: (15, 2), rows r1..r15. on_table: (15,) bool (False for
    potted reds; their rows are ignored). width, length: the cloth (x, y extents).
    """

    white: np.ndarray
    reds: np.ndarray
    on_table: np.ndarray
    width: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "white", np.asarray(self.white, dtype=np.float64).reshape(2))
        object.__setattr__(self, "reds", np.asarray(self.reds, dtype=np.float64).reshape(-1, 2))
        object.__setattr__(self, "on_table", np.asarray(self.on_table, dtype=bool).reshape(-1))
        if self.reds.shape[0] != self.on_table.shape[0]:
            raise ValueError("reds and on_table must have one row per red")


def balls_from_state(state, table) -> Balls:
    """From a game ``BallState`` (ids ``white``, ``r1``..``r15``; potted reds are
    POCKETED) on ``table`` (a physics Table)."""
    ids = list(state.ids)
    on = state.motion != 4  # POCKETED
    w = ids.index("white")
    rows = [ids.index(r) if r in ids else -1 for r in RED_IDS]
    reds = np.array([state.pos[i] if i >= 0 else (0.0, 0.0) for i in rows])
    on_table = np.array([bool(on[i]) if i >= 0 else False for i in rows])
    return Balls(state.pos[w], reds, on_table, table.width, table.length)


def balls_from_observation(obs, encoding: str, width: float, length: float) -> Balls:
    """From one ``tuples`` observation (per red: x_r, y_r, potted, x_w, y_w) or
    ``positions`` observation (per ball, white first: x, y, potted), positions
    normalised by the cloth's width (x) and length (y)."""
    a = np.asarray(obs, dtype=np.float64).reshape(-1)
    if encoding == "tuples":
        t = a.reshape(N_REDS, 5)
        reds = t[:, :2] * (width, length)
        on = t[:, 2] < 0.5
        white = t[0, 3:5] * (width, length)
    elif encoding == "positions":
        t = a.reshape(N_REDS + 1, 3)
        white = t[0, :2] * (width, length)
        reds = t[1:, :2] * (width, length)
        on = t[1:, 2] < 0.5
    else:
        raise ValueError(f"ball positions cannot be read from a {encoding!r} observation; "
                         "use the env info or the game state")
    return Balls(white, reds, on, width, length)


def balls_from_info(info: dict, width: float, length: float) -> Balls:
    """From an env info dict with ``balls``: {id: (x, y) metres} for the balls
    on the table (a red missing from it is potted)."""
    balls = info.get("balls")
    if balls is None:
        raise ValueError("env info carries no 'balls' entry with ball positions")
    white = balls["white"]
    reds = np.zeros((N_REDS, 2))
    on = np.zeros(N_REDS, dtype=bool)
    for k, rid in enumerate(RED_IDS):
        if rid in balls and balls[rid] is not None:
            reds[k] = balls[rid][:2] if not isinstance(balls[rid], dict) else (balls[rid]["x"], balls[rid]["y"])
            on[k] = True
    if isinstance(white, dict):
        white = (white["x"], white["y"])
    return Balls(np.asarray(white[:2], dtype=np.float64), reds, on, width, length)


def swept_disc_clear(start: np.ndarray, end: np.ndarray, others: np.ndarray, min_dist: float) -> np.ndarray:
    """For each centre in ``others`` (k, 2): True when it lies at least
    ``min_dist`` from the segment [start, end] -- a disc of radius R moving
    from start to end touches no ball of radius R when min_dist = 2R."""
    others = np.asarray(others, dtype=np.float64).reshape(-1, 2)
    d = end - start
    L2 = float(d @ d)
    rel = others - start
    if L2 <= 0.0:
        dist = np.hypot(rel[:, 0], rel[:, 1])
    else:
        s = np.clip(rel @ d / L2, 0.0, 1.0)
        closest = start + s[:, None] * d
        diff = others - closest
        dist = np.hypot(diff[:, 0], diff[:, 1])
    return dist >= min_dist


@dataclass(frozen=True)
class ExpertShot:
    """The expert's choice: target red (index 0..14 and id), power in [0, 1],
    angle (rad, counter-clockwise from +x), whether the path was clear, and
    the distance (m) the white travels to the contact point."""

    target: int
    target_id: str
    power: float
    angle: float
    clear: bool
    distance: float


@dataclass(frozen=True)
class Expert:
    """The paper's simple expert (see the module docstring).

    choice: ``"first"`` or ``"nearest"`` (the order reds are tried in).
    max_speed: cue speed at power 1 (m/s, the game's ``max_speed``).
    arrive_speed: white speed wanted at contact (m/s). clearance: extra margin
    (m) beyond 2R for a path to count as clear. min_power: floor on power.
    prefer_clear: take the first red with a clear path (the paper's expert,
    default); False takes the first red in the order whatever lies between
    (the white then meets a red on the way: +0.5 all the same). A rule
    without the path test is a smoother function of the table, far quicker
    for a network to imitate (docs/players.md).
    """

    choice: str = "first"
    max_speed: float = 6.0
    arrive_speed: float = 1.0
    clearance: float = 1e-3
    prefer_clear: bool = True
    min_power: float = 0.02
    R: float = _R
    m_ball: float = _M_BALL
    m_cue: float = _M_CUE
    u_s: float = _U_S
    u_r: float = _U_R
    g: float = _G

    def __post_init__(self) -> None:
        if self.choice not in CHOICES:
            raise ValueError(f"unknown expert choice {self.choice!r}; known: {', '.join(CHOICES)}")

    def choose(self, balls: Balls) -> ExpertShot | None:
        """The shot, or None when no red is on the table."""
        idx = np.flatnonzero(balls.on_table)
        if idx.size == 0:
            return None
        w = balls.white
        reds = balls.reds[idx]
        vec = reds - w
        dist = np.hypot(vec[:, 0], vec[:, 1])
        best = None
        order = np.arange(idx.size) if self.choice == "first" else np.lexsort((idx, dist))
        for j in order:
            if dist[j] <= 1e-12:
                continue
            u = vec[j] / dist[j]
            contact = reds[j] - 2.0 * self.R * u
            others = np.delete(reds, j, axis=0)
            clear = bool(np.all(swept_disc_clear(w, contact, others, 2.0 * self.R + self.clearance)))
            if clear or not self.prefer_clear:
                best = (j, clear)
                break
            if best is None:
                best = (j, False)
        if best is None:
            return None
        j, clear = best
        travel = max(0.0, float(dist[j]) - 2.0 * self.R)
        angle = math.atan2(vec[j, 1], vec[j, 0]) % (2.0 * math.pi)
        return ExpertShot(int(idx[j]), RED_IDS[int(idx[j])], self.power_for(travel), angle, clear, travel)

    def speed_at(self, v0: float, d: float) -> float:
        """White speed (m/s) after travelling d metres from ball speed v0 (centre hit)."""
        mu_s = self.u_s * self.g
        slide = 12.0 * v0 * v0 / (49.0 * mu_s)  # distance covered while sliding
        if d <= slide:
            return math.sqrt(max(0.0, v0 * v0 - 2.0 * mu_s * d))
        vr = 5.0 / 7.0 * v0
        return math.sqrt(max(0.0, vr * vr - 2.0 * self.u_r * self.g * (d - slide)))

    def power_for(self, distance: float) -> float:
        """Power that brings the white to ``distance`` at ``arrive_speed``."""
        lo, hi = 0.0, 50.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.speed_at(mid, distance) < self.arrive_speed:
                lo = mid
            else:
                hi = mid
        V0 = hi * (1.0 + self.m_ball / self.m_cue) / 2.0
        return float(min(1.0, max(self.min_power, V0 / self.max_speed)))

    def action(self, balls: Balls, encoding: str = "vector") -> np.ndarray:
        """The shot in the env's action encoding, (action_size,); a soft shot
        straight up the table when no red is left."""
        shot = self.choose(balls)
        if shot is None:
            return encode_shots([self.min_power], [math.pi / 2], encoding)[0]
        return encode_shots([shot.power], [shot.angle], encoding)[0]
