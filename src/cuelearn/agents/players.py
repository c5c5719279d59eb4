"""Players on one footing: each maps a batch of observations (and, for the
expert, the ball positions of each table) to a batch of actions in the env's
action encoding.

* ``RandomPlayer``: power uniform in [0, 1], angle uniform on the circle
  (drawn as a shot and then encoded, so the ``vector`` encoding's square
  does not bias it towards the diagonals).
* ``ExpertPlayer``: the paper's expert (``Expert``) played with a rank's spread.
* ``NetworkPlayer``: the paper's network; the shot played is drawn about its
  output by ``Exploration`` (rank + confidence). ``rank`` fixes the skill
  spread; ``explore=0`` plays at that spread only (evaluation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .actions import action_size, decode_actions, encode_shots
from .exploration import Exploration, draw_rows
from .expert import Balls, Expert

__all__ = ["Player", "RandomPlayer", "ExpertPlayer", "NetworkPlayer"]


class Player:
    """Base class: ``act(obs, balls, rng) -> (B, action_size)`` actions.

    ``needs_balls`` says whether ``balls`` (one ``Balls`` per table) must be given.
    ``rng``: one ``numpy.random.Generator`` for the batch, or a sequence of
    B Generators, one per table row, each row's draws taken from its own
    (``exploration.draw_rows``), so a table's shots do not depend on which
    tables share the batch.
    """

    name = "player"
    needs_balls = False
    action_encoding = "vector"

    def act(self, obs: np.ndarray, balls: Sequence[Balls] | None, rng: np.random.Generator) -> np.ndarray:
        raise NotImplementedError


@dataclass
class RandomPlayer(Player):
    action_encoding: str = "vector"
    name: str = "random"

    def act(self, obs, balls, rng):
        n = np.asarray(obs).shape[0]
        if isinstance(rng, np.random.Generator):
            power = rng.uniform(0.0, 1.0, n)
            angle = rng.uniform(0.0, 2.0 * math.pi, n)
        else:  # one generator per row: its power, then its angle
            shots = draw_rows(rng, n, lambda g: (g.uniform(0.0, 1.0), g.uniform(0.0, 2.0 * math.pi))).reshape(-1, 2)
            power, angle = shots[:, 0], shots[:, 1]
        return encode_shots(power, angle, self.action_encoding)


@dataclass
class ExpertPlayer(Player):
    expert: Expert = field(default_factory=Expert)
    rank: float = 0.0
    action_encoding: str = "vector"
    name: str = "expert"
    needs_balls = True

    def __post_init__(self) -> None:
        self.noise = Exploration(rank=self.rank, explore=0.0, confidence=1.0, max_speed=self.expert.max_speed)

    def act(self, obs, balls, rng):
        if balls is None:
            raise ValueError("the expert player needs the ball positions of every table")
        acts = np.stack([self.expert.action(b, "angle") for b in balls])
        power, angle = decode_actions(acts, "angle")
        if self.rank > 0:
            power, angle = self.noise.sample(power, angle, rng)
        return encode_shots(power, angle, self.action_encoding)


@dataclass
class NetworkPlayer(Player):
    """The network's output, decoded as a shot, is the mean of the Gaussian
    the played shot is drawn from (``exploration``)."""

    learner: "object"  # network.Learner (kept untyped so this module needs no torch import)
    exploration: Exploration = field(default_factory=Exploration)
    action_encoding: str = "vector"
    name: str = "network"

    def __post_init__(self) -> None:
        if self.learner.config.output_size != action_size(self.action_encoding):
            raise ValueError(f"the network has {self.learner.config.output_size} outputs but the "
                             f"{self.action_encoding!r} action encoding needs {action_size(self.action_encoding)}")

    def mean_shots(self, obs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Network outputs and the shots they encode (powers, angles)."""
        out = self.learner.predict(obs)
        power, angle = decode_actions(out, self.action_encoding)
        return out, power, angle

    def act(self, obs, balls, rng, confidence=None):
        """Shots drawn about the network's outputs; ``confidence``: one per
        table (B,) instead of the player's own."""
        _, power, angle = self.mean_shots(obs)
        p, a = self.exploration.sample(power, angle, rng, confidence)
        return encode_shots(p, a, self.action_encoding)
