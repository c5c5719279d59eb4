"""The one player interface, and the players that need no training.

Every player answers, for a batch of B tables::

    actions = player.act(obs, balls, rng, tables=None)     # (B, k) in player.action's encoding

* ``obs``: the B observations in ``player.observation``'s encoding;
* ``balls``: one ``encodings.Balls`` per table when ``player.needs_balls``,
  else None;
* ``rng``: one ``numpy.random.Generator`` for the whole batch (drawn from in
  table order), or a sequence of B Generators, one per table, so that what a
  table gets does not depend on which tables share its batch (``rows``);
* ``tables``: the table slots (B,) ints the rows belong to, for players that
  keep something per table (a network's confidence in play); default 0..B-1.

After the shots are played, ``player.observe(Transition(...))`` hands it
the outcome: a learning player learns from it (``learning`` is True) and
returns one ``Update`` per row; a playing player may update what it keeps
per table. ``player.reset(tables)`` says a new game starts on those tables
(all, when None): what it kept for them is forgotten. ``act`` may leave
per-row extras in ``player.last`` (a dict of (B,) arrays, e.g. the
network's mean shot) for logs.

Players are built from spec strings by ``loader.load_player``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..encodings import Balls, decode_actions, encode_shots
from .expert import Expert
from .noise import ExecutionNoise
from .reinforcement import Update
from .rng import rows

__all__ = ["Player", "Transition", "Update", "RandomPlayer", "ExpertPlayer"]


@dataclass
class Transition:
    """What B shots did: the observations they were played from, their
    actions, rewards (turn scores), the balls before them (when the player
    needs balls), the table slots (default 0..B-1) and, where known, whether
    each shot potted the white."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    balls: Sequence[Balls] | None = None
    tables: np.ndarray | None = None
    white_potted: np.ndarray | None = None


class Player:
    """Base class of every player (module docstring)."""

    name: str = "player"
    observation: str = "tuples"
    action: str = "vector"
    table: str = "pool-7ft"
    max_speed: float = 6.0
    rank: float = 0.0
    needs_balls: bool = False
    learning: bool = False
    # a row's action depends on that row alone (not on the batch it came in): False for
    # networks, whose batched float32 products round a row differently with the batch size
    batch_invariant: bool = True
    last: dict[str, np.ndarray] | None = None

    def act(self, obs: np.ndarray, balls: Sequence[Balls] | None, rng, tables=None) -> np.ndarray:
        raise NotImplementedError

    def observe(self, transition: Transition) -> list[Update] | None:
        """The outcome of the last shots; learning players learn from it."""
        return None

    def reset(self, tables=None) -> None:
        """New games start on ``tables`` (all when None): forget what was kept for them."""

    def describe(self) -> dict[str, Any]:
        """What a report or a node says about the player (JSON-able)."""
        return {"player": self.name, "observation": self.observation, "action": self.action,
                "table": self.table, "max_speed": self.max_speed, "rank": self.rank, "learning": self.learning}


class RandomPlayer(Player):
    """Power uniform in [0, 1], angle uniform on the circle (drawn as a shot,
    then encoded, so the ``vector`` encoding's square does not bias it)."""

    name = "random"

    def __init__(self, action: str = "vector"):
        self.action = action

    def act(self, obs, balls, rng, tables=None):
        n = np.asarray(obs).shape[0]
        gens = rows(rng, n)
        if gens is None:
            power = rng.uniform(0.0, 1.0, n)
            angle = rng.uniform(0.0, 2.0 * math.pi, n)
        else:
            draws = np.array([(g.uniform(0.0, 1.0), g.uniform(0.0, 2.0 * math.pi)) for g in gens]).reshape(n, 2)
            power, angle = draws[:, 0], draws[:, 1]
        return encode_shots(power, angle, self.action)


class ExpertPlayer(Player):
    """The paper's expert (``Expert``) played with the execution noise of a rank (``noise``)."""

    name = "expert"
    needs_balls = True

    def __init__(self, expert: Expert | None = None, rank: float = 0.0, action: str = "vector"):
        self.expert = expert if expert is not None else Expert()
        self.rank = float(rank)
        self.action = action
        self.max_speed = self.expert.max_speed
        self.noise = ExecutionNoise(self.rank, self.expert.max_speed)

    def act(self, obs, balls, rng, tables=None):
        if balls is None:
            raise ValueError("the expert player needs the ball positions of every table")
        power, angle = decode_actions(self.expert.actions(balls, "angle"), "angle")
        if self.rank > 0:
            power, angle, *_ = self.noise.perturb(rng, power, angle)
        return encode_shots(power, angle, self.action)
