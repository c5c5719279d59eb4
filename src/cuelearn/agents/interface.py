"""The one player interface: ``Player``, what it is told (``Transition``) and what learning did (``Update``).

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

Players are built from spec strings by ``loader.load_player``. This module
sits at the bottom of ``agents``: it imports no player.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..encodings import Balls

__all__ = ["Player", "Transition", "Update"]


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


@dataclass
class Update:
    """What learning did with one shot: target source (``"played"``, ``"expert"``
    or None), the squared error before the step (NaN without a step; summed over
    the four samples with mirrors), replay steps taken, and the player's
    confidence after it (NaN where the player has none)."""

    source: str | None
    loss: float
    replayed: int = 0
    confidence: float = float("nan")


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
    games: tuple[str, ...] = ("paper",)  # the games it plays (``game.rules.GAMES``)

    def act(self, obs: np.ndarray, balls: Sequence[Balls] | None, rng, tables=None) -> np.ndarray:
        raise NotImplementedError

    def rule_shot(self, frame, rng) -> dict:
        """One shot of a nine-ball or eight-ball frame (``game.RulesFrame``, the
        shooter's turn): ``frame.play``'s keyword arguments. Players that play
        those games (``games``) override it."""
        raise ValueError(f"player {self.name} plays {', '.join(self.games)}, not {frame.game}")

    def rule_option(self, frame, rng) -> str:
        """The option taken when the rules give this player a choice
        (``frame.options``, e.g. ``play`` or ``pass_back`` after a push out):
        by default the first, play the table as it lies."""
        return frame.options[0]

    def plays(self, game: str) -> None:
        """ValueError (one sentence) unless the player plays ``game``."""
        if game not in self.games:
            raise ValueError(f"player {self.name} plays {', '.join(self.games)}, not {game}")

    def observe(self, transition: Transition) -> list[Update] | None:
        """The outcome of the last shots; learning players learn from it."""
        return None

    def reset(self, tables=None) -> None:
        """New games start on ``tables`` (all when None): forget what was kept for them."""

    def describe(self) -> dict[str, Any]:
        """What a report or a node says about the player (JSON-able)."""
        return {"player": self.name, "observation": self.observation, "action": self.action,
                "table": self.table, "max_speed": self.max_speed, "rank": self.rank, "learning": self.learning}
