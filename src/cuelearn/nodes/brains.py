"""What plays inside a player node: an ``agents`` player fed from the wire's balls messages.

A brain turns the balls messages of several tables into one shot each (one batched call to
the player), and, when it learns, takes each shot's reply as the training signal. The
player never sees physics: only the contract's ball positions, its shots and their scores.

* ``random``: ``agents.RandomPlayer``; ``expert``: ``agents.ExpertPlayer`` (the paper's
  expert at the given rank). Both are for tests and baselines and never learn.
* a run folder or weights file: ``agents.NetworkPlayer`` (see ``network_brain``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from . import contract as C
from .contract import ShotRequest

BUILTIN = ("random", "expert")


@dataclass
class Decision:
    """One table's shot and what the brain needs to learn from its reply."""

    request: ShotRequest
    context: Any = None


class Brain:
    """Base class. ``act`` gets balls messages (one per table) and returns one ``Decision`` each."""

    name = "brain"
    learning = False

    def act(self, balls_messages: Sequence[Mapping[str, Any]]) -> list[Decision]:
        raise NotImplementedError

    def learn(self, decision: Decision, reply: Mapping[str, Any], game: Any = None) -> None:
        """Called with every shot reply, and the ``GameRecord`` of the game it belongs to
        (brains that do not learn ignore it)."""

    def game_over(self, game: Any, cleared: bool) -> None:
        """Called when a game ends (``cleared``: every red potted)."""

    def checkpoint(self, final: bool = False) -> str | None:
        """Write a checkpoint if the brain learns; returns where (or None)."""
        return None

    def describe(self) -> dict[str, Any]:
        return {"player": self.name, "learning": self.learning}


def balls_from_message(message: Mapping[str, Any], width: float, length: float):
    """``agents.Balls`` (white, reds r1..r15, on_table) from a contract balls message or shot reply."""
    from cuelearn.agents import Balls

    by_id = {b["id"]: b for b in message["balls"]}
    w = by_id[C.BALL_IDS[0]]
    reds = np.array([(by_id[r]["x"], by_id[r]["y"]) for r in C.RED_IDS], dtype=np.float64)
    on = np.array([not by_id[r]["potted"] for r in C.RED_IDS], dtype=bool)
    return Balls(np.array((w["x"], w["y"])), reds, on, width, length)


def state_from_message(message: Mapping[str, Any]):
    """A ``physics.BallState`` at rest from a balls message (potted balls ``POCKETED``)."""
    from cuelearn.physics import BallState

    ids = [b["id"] for b in message["balls"]]
    pos = np.array([(b["x"], b["y"]) for b in message["balls"]], dtype=np.float64)
    potted = np.array([b["potted"] for b in message["balls"]], dtype=bool)
    return BallState.from_arrays(ids, pos, pocketed=potted)


class AgentBrain(Brain):
    """An ``agents.Player`` that does not learn (``random``, ``expert``)."""

    def __init__(self, player, table: str = "pool-7ft", seed: int | None = None):
        from cuelearn.physics import get_table

        t = get_table(table)
        self.width, self.length = t.width, t.length
        self.player = player
        self.name = getattr(player, "name", type(player).__name__)
        self.rng = np.random.default_rng(seed)

    def _observations(self, balls_messages) -> np.ndarray:
        # random and expert players read no observation; one placeholder row per table
        return np.zeros((len(balls_messages), 1), dtype=np.float32)

    def act(self, balls_messages):
        from cuelearn.agents import decode_actions

        balls = [balls_from_message(m, self.width, self.length) for m in balls_messages]
        obs = self._observations(balls_messages)
        actions = self.player.act(obs, balls if self.player.needs_balls else None, self.rng)
        power, angle = decode_actions(actions, self.player.action_encoding)
        return [Decision(ShotRequest(float(p), float(a)), None) for p, a in zip(power, angle)]


def make_brain(spec: str, *, table: str | None = None, rank: float | None = None, learn: bool = False,
               seed: int | None = None, out: str | None = None, **options) -> Brain:
    """The brain for ``RUN_OR_WEIGHTS``: ``random``, ``expert`` or a run folder / weights file.

    Raises ``ValueError`` (one sentence) for a bad spec or a file that cannot be loaded.
    """
    if spec in BUILTIN:
        if learn:
            raise ValueError(f"the {spec} player does not learn; --learn needs a run folder or a weights file")
        from cuelearn.agents import ExpertPlayer, RandomPlayer
        from cuelearn.agents.expert import Expert

        table = table or "pool-7ft"
        if spec == "random":
            return AgentBrain(RandomPlayer(), table, seed)
        from cuelearn.game import DEFAULT_MAX_SPEED

        return AgentBrain(ExpertPlayer(expert=Expert(max_speed=DEFAULT_MAX_SPEED), rank=float(rank or 0.0)), table, seed)
    from .network_brain import load_network_brain

    return load_network_brain(spec, table=table, rank=rank, learn=learn, seed=seed, out=out, **options)
