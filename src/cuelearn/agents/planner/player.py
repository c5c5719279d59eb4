"""``PlannerPlayer``: the shot planner as a player of the env (``act``), for
whole strikes (``plan`` / ``execute``) and as a cheap teacher (``teach``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ...encodings import Balls, encode_shots
from ..noise import ExecutionNoise
from ..interface import Player
from ..rng import RngLike, check_rng
from .config import PlannerConfig
from .search import Plan, Planner
from .sequence import make_planner
from ...game.rules import GAMES

__all__ = ["PlannerPlayer", "PlannerTeacher", "Shots"]


@dataclass
class Shots:
    """Strikes for a batch of tables: power in [0, 1] (V0 / max_speed), angle
    (rad, the direction the white is sent), theta (deg), a, b (ball radii)."""

    power: np.ndarray
    angle: np.ndarray
    theta: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def strikes(self, max_speed: float = 6.0) -> np.ndarray:
        """(B, 5) rows V0, phi (deg), theta, a, b for ``simulate_batch``."""
        return np.stack([self.power * max_speed, np.degrees(self.angle) % 360.0, self.theta, self.a, self.b], axis=1)


class PlannerPlayer(Player):
    """The planner (``cuelearn.agents.planner``) as a player.

    ``PlannerPlayer(PlannerConfig(rank=1))`` or ``PlannerPlayer(rank=1, spin=True)``.

    * ``act(obs, balls, rng)``: the env's actions, the planned shots played
      with the execution noise of the planner's rank (power and angle: the
      env's ``vector`` action strikes the white in its centre).
    * ``plan(balls_list, rng) -> Plan``: the intended shots (no execution
      noise), arrays power, angle, theta, a, b (and what the planner expected).
    * ``execute(balls_list, rng) -> Shots``: the planned shots played with the
      noise (theta, a and b perturbed too with ``spin`` or ``tip_noise``).
    * ``teach(balls_list) -> actions``: teacher mode (geometry and one
      refinement pass), the env's actions without noise.

    ``rng``: one Generator for the batch or one per table
    (``rng.generator_for``).
    """

    needs_balls = True
    games = GAMES

    def __init__(self, config: PlannerConfig | None = None, *, action: str = "vector", name: str | None = None,
                 **settings):
        if config is None:
            config = PlannerConfig.from_mapping(settings)
        elif settings:
            config = PlannerConfig.from_mapping({**config.to_dict(), **settings})
        self.config = config
        self.action = action
        self.table, self.max_speed, self.rank = config.table, config.max_speed, config.rank
        self.name = name or _name(config)
        self.planner = make_planner(config)
        self.noise = ExecutionNoise(config.rank, config.max_speed)
        self.last_plan: Plan | None = None
        self._teacher = None
        self.last_teach_plan: Plan | None = None
        self._rule_planner = None

    def rule_shot(self, frame, rng) -> dict:
        """A shot of a nine-ball or eight-ball frame (``planner.rule_games``), planned
        and played at this planner's rank, on the frame's table."""
        if self._rule_planner is None:
            from .rule_games import RuleGamePlanner

            c = self.config
            self._rule_planner = RuleGamePlanner(c.rank, c.max_speed, finalists=c.finalists,
                                                 noise_samples=c.noise_samples, max_cut_deg=c.max_cut_deg,
                                                 sim_break=c.search == "sequence" and c.sim_break)
        return self._rule_planner.shot(frame, rng)

    def plan(self, balls_list: Sequence[Balls], rng: RngLike) -> Plan:
        if len(balls_list) == 0:
            raise ValueError("the planner needs the ball positions of at least one table")
        p = self.planner.plan(list(balls_list), rng)
        self.last_plan = p
        return p

    def execute(self, balls_list: Sequence[Balls], rng: RngLike) -> Shots:
        """Plan, then play each table's shot with the execution noise (each
        row's normals from its own generator, after its planning draws)."""
        p = self.plan(balls_list, rng)
        if self.config.spin or self.config.tip_noise:
            out = self.noise.perturb(rng, p.power, p.angle, p.theta, p.a, p.b)
        else:
            pw, an, _, _, _ = self.noise.perturb(rng, p.power, p.angle)
            out = (pw, an, p.theta.copy(), p.a.copy(), p.b.copy())
        return Shots(*out)

    def act(self, obs, balls, rng, tables=None):
        if balls is None:
            raise ValueError("the planner player needs the ball positions of every table")
        if self.config.spin or self.config.tip_noise:
            raise ValueError("a planner with spin or tip_noise plays whole strikes (theta, a, b), which the env's "
                             f"{self.action!r} action cannot carry; use execute() and play the strike")
        check_rng(rng, len(balls))
        s = self.execute(balls, rng)
        return encode_shots(s.power, s.angle, self.action)

    def teach(self, balls_list: Sequence[Balls]) -> np.ndarray:
        """Teacher mode: the env's actions (no noise) from geometry and one
        refinement pass; the same whatever this player's ``teacher`` setting
        (``PlannerTeacher`` with this player's settings)."""
        if self._teacher is None:
            self._teacher = PlannerTeacher(config=self.config)
        actions = self._teacher.actions(balls_list, self.action)
        self.last_teach_plan = self._teacher.last_plan
        return actions


def _name(cfg: PlannerConfig) -> str:
    extra = ",teacher" if cfg.teacher else ""
    extra += ",spin" if cfg.spin else ""
    extra += f",search={cfg.search}" if cfg.search != "greedy" else ""
    return f"planner:rank={cfg.rank:g}{extra}"


class PlannerTeacher:
    """The planner in teacher mode as the expert of negative reinforcement
    (``agents.teachers.make_expert``): the shot it would play, no noise, for
    each table; geometry and one refinement pass (``PlannerConfig.teacher``)."""

    def __init__(self, max_speed: float = 6.0, table: str = "pool-7ft", config: PlannerConfig | None = None):
        base = config if config is not None else PlannerConfig(max_speed=float(max_speed), table=table)
        self.config = PlannerConfig.from_mapping({**base.to_dict(), "teacher": True})
        self.planner = Planner(self.config)
        self.last_plan: Plan | None = None

    def plans(self, balls_list: Sequence[Balls]) -> Plan:
        """The teacher's plans (which red and pocket, its power and angle, the kind of shot)."""
        # teacher mode draws no random numbers; the planner's API takes a generator all the same
        self.last_plan = self.planner.plan(list(balls_list), np.random.default_rng(0))
        return self.last_plan

    def actions(self, balls_list: Sequence[Balls], encoding: str = "vector") -> np.ndarray:
        p = self.plans(balls_list)
        return encode_shots(p.power, p.angle, encoding)

    def action(self, balls: Balls, encoding: str = "vector") -> np.ndarray:
        return self.actions([balls], encoding)[0]
