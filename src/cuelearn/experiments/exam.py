"""Playing-ability exams: Billiard University Exam I - Fundamentals (``bu1``).

The drills are data (``cuelearn/data/exam/NAME.json``: positions in diamonds,
x across the short side, y along the long side, docs/exam.md); this module
lays each shot out on the player's table, asks the player for a shot through
the one player interface (``act``, or ``execute`` for a player that plays
whole strikes with spin), simulates it and scores the drill by the exam's
rules:

* progressive drills (F1-F5): start at position 4, one up after a success,
  one down after a miss, never below 1 or above 7; 10 shots; score = final
  position + one bonus point per success at position 7, at most 10
  (``progressive_score``);
* fixed drills (F6-F8): each shot attempted a set number of times, one point
  per success (``count_score``).

A shot succeeds when the drill's object ball goes in the drill's pocket and
the cue ball meets the drill's demand (stops over the ghost ball, ends in a
target, hits the wagon-wheel target ball, the cushion rule of F5, no scratch
where it is not allowed). A player that takes a drill's intent (the
planner: ``takes_intent``) is told it as an ``agents.ShotIntent`` (the
ball, the pocket, the cue ball's zone in metres, the cushion rule;
``_Shooter.intent``) and shown the wagon-wheel target ball; any other player
is shown only the cue ball and the object ball and plays its own game, so
it meets the cue-ball demands only as far as its own choice of shot does
(docs/exam.md).

The Fargo estimate: Exam II (run-outs, safeties, kicks, banks, break) needs
nine-ball, so the BU score (Exam I + Exam II, 0..200) is taken as twice the
Exam I score, and the BU Rating Comparisons chart is read by linear
interpolation between the lower edges of neighbouring bands (``fargo_from_bu``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..encodings import Balls, decode_actions
from ..encodings.observations import ObservationEncoding
from ..game import BALL_IDS, N_REDS
from ..physics import POCKETED, BallParams, BallState, Strike, get_table, simulate
from ..physics.events import EV_BALL_BALL, EV_CUSHION, EV_JAW
from ..agents.interface import CueZone, ShotIntent

__all__ = ["EXAMS", "EXAM_DIR", "load_exam", "progressive_step", "progressive_score", "count_score", "fargo_from_bu",
           "run_exam", "oracle_exam", "layout_feasibility",
           "ExamResult"]

EXAM_DIR = Path(__file__).resolve().parents[1] / "data" / "exam"
EXAMS: tuple[str, ...] = ("bu1",)  # exams that can be played (one data file each)
CUE, OBJECT, TARGET = "white", "r1", "target"  # ids on the simulated table; the player reads CUE and OBJECT
PLACE_MARGIN = 0.001  # m: a ball's centre kept this far inside the cloth's edge beyond its radius


def load_exam(name: str) -> dict:
    """The exam's data (``data/exam/NAME.json``); ValueError (one sentence) for an unknown name."""
    if name not in EXAMS:
        raise ValueError(f"unknown exam {name!r}; known: {', '.join(EXAMS)}")
    return json.loads((EXAM_DIR / f"{name}.json").read_text())


def progressive_step(pos: int, success: bool, lowest: int = 1, highest: int = 7) -> tuple[int, int]:
    """One shot of BU progressive practice: (the next position, bonus points
    earned). Up one after a success, down one after a miss; a success at
    ``highest`` stays there and earns a bonus point, a miss at ``lowest`` stays."""
    if success:
        return (pos, 1) if pos == highest else (pos + 1, 0)
    return (pos - 1 if pos > lowest else pos), 0


def progressive_score(successes: Sequence[bool], start: int = 4, lowest: int = 1, highest: int = 7,
                      max_score: int = 10) -> int:
    """A progressive drill's score: the position after the last shot plus one
    bonus point per success at ``highest``, at most ``max_score``."""
    pos, bonus = start, 0
    for ok in successes:
        pos, extra = progressive_step(pos, bool(ok), lowest, highest)
        bonus += extra
    return min(max_score, pos + bonus)


def count_score(successes: Sequence[bool]) -> int:
    """A fixed drill's score: one point per successful attempt."""
    return int(sum(bool(s) for s in successes))


def fargo_from_bu(bu_score: float, chart: dict) -> float:
    """FargoRate points for a BU score (0..200) from the BU Rating Comparisons
    chart: linear between the lower edges (BU score, Fargo) of neighbouring
    bands; above the lower edge of the open top band, its lower Fargo edge plus
    ``top_slope`` Fargo per BU point."""
    bands = chart["bands"]
    knots_bu = [float(b[0]) for b in bands]
    knots_f = [float(b[2]) for b in bands]
    s = min(max(float(bu_score), 0.0), 200.0)
    if s >= knots_bu[-1]:
        return knots_f[-1] + float(chart["top_slope"]) * (s - knots_bu[-1])
    return float(np.interp(s, knots_bu, knots_f))


@dataclass
class ExamResult:
    """Per-drill scores and the totals (``to_json`` gives the command's reply)."""

    spec: str
    exam: str
    table: str
    seed: int
    drills: list[dict]
    total: int
    bu_score_assumed: int
    fargo_estimate: float
    placement: str

    def to_json(self) -> dict:
        return {"spec": self.spec, "exam": self.exam, "table": self.table, "seed": self.seed,
                "drills": self.drills, "total": self.total, "max": sum(d["max"] for d in self.drills),
                "placement": self.placement, "bu_score_assumed": self.bu_score_assumed,
                "fargo_estimate": round(self.fargo_estimate, 1),
                "fargo_method": "BU score taken as 2 x Exam I (Exam II not played); BU Rating Comparisons chart "
                                "interpolated linearly between band lower edges"}


class _Shooter:
    """Lays a drill shot out on the table, asks the player, simulates, judges."""

    def __init__(self, player, table_name: str):
        self.player = player
        self.table = get_table(table_name)
        self.R = BallParams().R
        self.dx, self.dy = self.table.width / 4.0, self.table.length / 8.0  # one diamond (m) across, along
        self.obs_encoding = ObservationEncoding(player.observation, self.table)

    def xy(self, d) -> np.ndarray:
        """Diamonds -> metres, kept on the cloth."""
        lo = self.R + PLACE_MARGIN
        return np.array([min(max(d[0] * self.dx, lo), self.table.width - lo),
                         min(max(d[1] * self.dy, lo), self.table.length - lo)])

    def intent(self, layout: dict, zone: dict | None, scratch_allowed: bool, cue: np.ndarray,
               obj: np.ndarray) -> ShotIntent:
        """The drill shot's demand as the player interface says it (``agents.ShotIntent``):
        the object ball (red row 0) into the drill's pocket, the cue ball's zone
        in metres (the ghost ball, a target rectangle, the wagon-wheel target
        ball: red row 1), the cushion rule, whether a scratch is allowed."""
        zone = layout.get("zone", zone)
        R = self.R
        cz = None
        if "target_ball" in layout:
            cz = CueZone("touch", ball=1)
        elif zone is not None and zone["kind"] == "ghost":
            u = (obj - cue) / np.linalg.norm(obj - cue)
            g = obj - 2.0 * R * u
            cz = CueZone("circle", (float(g[0]), float(g[1]), 2.0 * R))
        elif zone is not None and zone["kind"] == "rect":
            cz = CueZone("rect", (zone["x"][0] * self.dx, zone["x"][1] * self.dx, zone["y"][0] * self.dy,
                                  zone["y"][1] * self.dy), reach=R if zone["overlap"] else 0.0)
        elif zone is not None:
            raise ValueError(f"unknown zone kind {zone['kind']!r}")
        needs_cue_ball = cz is not None or "cue_cushions" in layout
        # the wagon wheel allows one rail before the target ball; told as at most one cue-ball cushion in the
        # shot (stricter: the planner's simulation counts cushions, not their order)
        cushions = "at_most_one" if "target_ball" in layout else layout.get("cue_cushions")
        return ShotIntent(ball=0, pocket=self.table.pocket_index(layout["pocket"]), zone=cz,
                          cue_cushions=cushions, scratch_ok=scratch_allowed and not needs_cue_ball)

    def what_player_reads(self, cue: np.ndarray, obj: np.ndarray, target: np.ndarray | None = None):
        """The observation and ``Balls`` of the drill's table: the cue ball, the
        object ball as red row 0 and, for a player told the intent, the
        wagon-wheel target ball as red row 1 (``target``)."""
        pos = np.zeros((1, len(BALL_IDS), 2))
        motion = np.full((1, len(BALL_IDS)), POCKETED, dtype=np.int64)
        pos[0, BALL_IDS.index(CUE)], motion[0, BALL_IDS.index(CUE)] = cue, 0
        pos[0, BALL_IDS.index(OBJECT)], motion[0, BALL_IDS.index(OBJECT)] = obj, 0
        obs = self.obs_encoding.encode_batch(pos, motion)
        reds = np.zeros((N_REDS, 2))
        reds[0] = obj
        on = np.zeros(N_REDS, dtype=bool)
        on[0] = True
        if target is not None:
            reds[1], on[1] = target, True
        balls = [Balls(cue, reds, on, self.table.width, self.table.length)] if self.player.needs_balls else None
        return obs, balls

    def strike(self, cue, obj, rng, intent: ShotIntent | None = None, target=None) -> Strike:
        """The player's shot at this layout, as a strike of the cue ball; a
        player that takes a drill's intent is told ``intent`` (and shown ``target``)."""
        p = self.player
        told = intent is not None and getattr(p, "takes_intent", False)
        obs, balls = self.what_player_reads(cue, obj, target if told else None)
        execute = getattr(p, "execute", None)
        if told:
            s = execute(balls, [rng], intents=[intent])
            power, angle = float(s.power[0]), float(s.angle[0])
            theta, a, b = float(s.theta[0]), float(s.a[0]), float(s.b[0])
        elif callable(execute) and balls is not None:  # whole strikes (a planner with spin)
            s = execute(balls, [rng])
            power, angle = float(s.power[0]), float(s.angle[0])
            theta, a, b = float(s.theta[0]), float(s.a[0]), float(s.b[0])
        else:
            actions = np.asarray(p.act(obs, balls, [rng], np.array([0])), dtype=np.float64)
            pw, an = decode_actions(actions, p.action)
            power, angle, theta, a, b = float(pw[0]), float(an[0]), 0.0, 0.0, 0.0
        return Strike(CUE, power * p.max_speed, math.degrees(angle) % 360.0, theta, a, b)

    def play(self, layout: dict, zone: dict | None, scratch_allowed: bool, rng) -> bool:
        """Play one drill shot; True when it succeeds by the drill's rule."""
        cue, obj = self.xy(layout["cue"]), self.xy(layout["object"])
        ids, xy = [CUE, OBJECT], [cue, obj]
        if "target_ball" in layout:
            ids.append(TARGET)
            xy.append(self.xy(layout["target_ball"]))
        intent = self.intent(layout, zone, scratch_allowed, cue, obj) if getattr(self.player, "takes_intent", False) \
            else None
        strike = self.strike(cue, obj, rng, intent, xy[2] if "target_ball" in layout else None)
        result = simulate(self.table, BallState.at_rest(ids, np.array(xy)), strike, record=True)
        return judge(result, layout, zone, scratch_allowed, cue, obj, self)


def _cushions_before_target(result) -> int | None:
    """Cue-ball cushion contacts before it first touched the target ball (from
    the shot's event log), or None if it never touched it."""
    ids = result.state.ids
    w, t = ids.index(CUE), ids.index(TARGET)
    cushions = 0
    for k, b, o in zip(result.events.kind, result.events.ball, result.events.other):
        k, b, o = int(k), int(b), int(o)
        if b == w and k in (EV_CUSHION, EV_JAW):
            cushions += 1
        elif k == EV_BALL_BALL and {b, o} == {w, t}:
            return cushions
    return None


def judge(result, layout: dict, zone: dict | None, scratch_allowed: bool, cue0: np.ndarray, obj0: np.ndarray,
          shooter: _Shooter) -> bool:
    """The drill's success rule for one simulated shot (module docstring)."""
    potted = result.potted
    if potted.get(OBJECT) != layout["pocket"]:
        return False
    white_potted = CUE in potted
    zone = layout.get("zone", zone)
    needs_cue_ball = zone is not None or "target_ball" in layout or "cue_cushions" in layout
    if white_potted and (needs_cue_ball or not scratch_allowed):
        return False
    cushions = int(result.ball_cushion_hits[result.state.ids.index(CUE)])  # cushion and jaw contacts
    if "target_ball" in layout:
        # the wagon wheel: the cue ball must reach the target ball, a rail first allowed (at most one)
        before_target = _cushions_before_target(result)
        if before_target is None or before_target > 1:
            return False
    rule = layout.get("cue_cushions")
    if rule == "none" and cushions > 0:
        return False
    if rule == "required" and cushions == 0:
        return False
    if zone is None:
        return True
    white = result.state.pos[result.state.ids.index(CUE)]
    R = shooter.R
    if zone["kind"] == "ghost":
        # the ghost ball of the straight-in shot: touching the object ball on the cue ball's side
        u = (obj0 - cue0) / np.linalg.norm(obj0 - cue0)
        ghost = obj0 - 2.0 * R * u
        return bool(np.linalg.norm(white - ghost) < 2.0 * R)  # the cue ball overlaps the ghost-ball outline
    if zone["kind"] == "rect":
        x0, x1 = zone["x"][0] * shooter.dx, zone["x"][1] * shooter.dx
        y0, y1 = zone["y"][0] * shooter.dy, zone["y"][1] * shooter.dy
        gap = math.hypot(max(x0 - white[0], 0.0, white[0] - x1), max(y0 - white[1], 0.0, white[1] - y1))
        return bool(gap <= (R if zone["overlap"] else 0.0))
    raise ValueError(f"unknown zone kind {zone['kind']!r}")


def _rng(seed: int, drill: int, shot: int) -> np.random.Generator:
    """The generator of one drill shot: its own (seed, drill, shot) stream."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), 0xE8A, int(drill), int(shot)]))


def _play_drills(data: dict, play, seed: int) -> list[dict]:
    """Every drill by the exam's rules; ``play(layout, zone, scratch_allowed,
    rng) -> bool`` plays one shot."""
    prog = data["progressive"]
    drills = []
    for i, drill in enumerate(data["drills"]):
        zone, scratch = drill.get("zone"), bool(drill.get("scratch_allowed", False))
        if drill["kind"] == "progressive":
            by_pos = {lay["position"]: lay for lay in drill["layouts"]}
            successes, pos = [], prog["start"]
            for k in range(prog["shots"]):
                ok = play(by_pos[pos], zone, scratch, _rng(seed, i, k))
                successes.append(ok)
                pos, _ = progressive_step(pos, ok, prog["lowest"], prog["highest"])
            score = progressive_score(successes, prog["start"], prog["lowest"], prog["highest"], drill["max"])
        else:
            successes = [play(lay, zone, scratch, _rng(seed, i, k * drill["attempts"] + a))
                         for k, lay in enumerate(drill["layouts"]) for a in range(drill["attempts"])]
            score = count_score(successes)
        drills.append({"name": drill["name"], "score": int(score), "max": int(drill["max"]),
                       "successes": int(sum(successes)), "shots": len(successes)})
    return drills


def _result(data: dict, spec: str, exam: str, table: str, seed: int, drills: list[dict]) -> ExamResult:
    total = sum(d["score"] for d in drills)
    bu = 2 * total
    placement = next(name for lo, hi, name in data["placement"] if lo <= total <= hi)
    return ExamResult(spec, exam, table, int(seed), drills, total, bu, fargo_from_bu(bu, data["fargo_chart"]),
                      placement)


def run_exam(player, spec: str, exam: str = "bu1", seed: int = 0) -> ExamResult:
    """Play the exam with ``player`` (from ``agents.load_player``) on its table."""
    data = load_exam(exam)
    shooter = _Shooter(player, player.table)
    return _result(data, spec, exam, player.table, seed, _play_drills(data, shooter.play, seed))


# ----------------------------------------------------------------- the oracle: is each drill shot possible?

ORACLE_SPEEDS = (0.5, 0.75, 1.1, 1.6, 2.3, 3.2, 4.4, 5.8)  # m/s, cue speeds searched
ORACLE_TIPS = (-0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6)      # b: draw (-) to follow (+), ball radii
ORACLE_AIM_DEG, ORACLE_AIM_STEP_DEG = 2.0, 0.05           # aims searched about the ghost-ball line


class _Oracle:
    """Searches centre-line strikes (speed, follow/draw, aim about the ghost-ball
    line to the pocket centre and about the full-ball line) for one that meets the drill's rule, knowing the
    drill's intent: a shot succeeds when such a strike exists on the grid."""

    def __init__(self, table_name: str):
        self.shooter = _Shooter(_NoPlayer(), table_name)
        self.table = self.shooter.table
        self.found: dict[str, Strike | None] = {}

    def strikes(self, cue: np.ndarray, obj: np.ndarray, pocket: str) -> np.ndarray:
        R = self.shooter.R
        c = self.table.pockets[self.table.pocket_index(pocket), :2]
        u = (c - obj) / np.linalg.norm(c - obj)
        ghost = obj - 2.0 * R * u
        # about the ghost-ball line to the pocket centre, and about the full-ball line (a rail shot's
        # pocket is entered along the cushion, not toward the pocket centre)
        offsets = np.arange(-ORACLE_AIM_DEG, ORACLE_AIM_DEG + 1e-9, ORACLE_AIM_STEP_DEG)
        aims = np.concatenate([math.degrees(math.atan2(p[1] - cue[1], p[0] - cue[0])) + offsets
                               for p in (ghost, obj)])
        grid = np.array([(v, phi % 360.0, 0.0, 0.0, b) for v in ORACLE_SPEEDS for b in ORACLE_TIPS for phi in aims])
        return grid

    def search(self, layout: dict, zone: dict | None, scratch_allowed: bool) -> Strike | None:
        from ..physics import simulate_batch

        sh = self.shooter
        cue, obj = sh.xy(layout["cue"]), sh.xy(layout["object"])
        ids, xy = [CUE, OBJECT], [cue, obj]
        if "target_ball" in layout:
            ids.append(TARGET)
            xy.append(sh.xy(layout["target_ball"]))
        xy = np.array(xy)
        grid = self.strikes(cue, obj, layout["pocket"])
        B, n = grid.shape[0], len(ids)
        states = BallState(tuple(ids), np.broadcast_to(xy, (B, n, 2)).copy(), np.zeros((B, n, 2)),
                           np.zeros((B, n, 3)), np.zeros((B, n), dtype=np.int64))
        batch = simulate_batch(self.table, states, grid, 0)
        for b in range(B):
            res = batch.result(b)
            if "target_ball" in layout:  # the event log decides: replay the shot recorded
                if res.potted.get(OBJECT) != layout["pocket"] or np.allclose(res.state.pos[2], xy[2]):
                    continue
                res = simulate(self.table, BallState.at_rest(ids, xy), Strike(CUE, *grid[b]), record=True)
            if judge(res, layout, zone, scratch_allowed, cue, obj, sh):
                return Strike(CUE, *grid[b])
        return None

    def play(self, layout: dict, zone: dict | None, scratch_allowed: bool, rng=None) -> bool:
        key = json.dumps([layout, zone, scratch_allowed], sort_keys=True)
        if key not in self.found:
            self.found[key] = self.search(layout, zone, scratch_allowed)
        return self.found[key] is not None


class _NoPlayer:
    observation, needs_balls = "tuples", False


def layout_feasibility(exam: str = "bu1", table: str = "pool-9ft") -> dict[str, str]:
    """For each drill, one letter a layout (positions 1-7, or shots in order):
    ``y`` when the oracle finds a strike meeting the drill's rule, ``n`` when not."""
    oracle = _Oracle(table)
    out = {}
    for d in load_exam(exam)["drills"]:
        zone, scratch = d.get("zone"), bool(d.get("scratch_allowed", False))
        out[d["code"]] = "".join("y" if oracle.play(lay, zone, scratch) else "n" for lay in d["layouts"])
    return out


def oracle_exam(exam: str = "bu1", table: str = "pool-9ft") -> ExamResult:
    """The exam's score for a player that knows each drill's intent and plays
    without error: a shot succeeds when a centre-line strike of the search grid
    (``ORACLE_*``) meets the drill's rule. Not a player of the loader: it checks
    that the drills, as laid out here, can be made, and what the top looks like."""
    data = load_exam(exam)
    oracle = _Oracle(table)
    return _result(data, "oracle", exam, table, 0, _play_drills(data, oracle.play, 0))
