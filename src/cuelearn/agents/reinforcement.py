"""Positive and negative reinforcement (section 2.1.2), online, shot by shot.

After each shot played in state s with action a and turn score r:

* ``positive``: r > 0 -> train the network once on (s, a): the shot played
  becomes the target for the state it was played in. Otherwise nothing.
* ``negative``: as positive, and r < 0 (a potted white) -> train once on
  (s, expert(s)): the expert's shot for the same state is the target.
* ``negative-neutral``: as positive, and r <= 0 (a potted white, or a shot
  that hit no red and potted nothing) -> train once on (s, expert(s)).

The expert is asked for a shot exactly on the shots its variant names and on
no other (``target_source`` is the single place that decides).

One update is one back-propagation step on one sample (the paper's online
rule). Optional experience replay (Lin 1992; ``replay_size`` > 0), off by
default as in the paper:

* ``replay_targets="positive"``: every positive shot is also kept in a ring
  buffer of that many past positive shots, and after each online update on
  a positive shot ``replay_steps`` more steps are taken on positives drawn
  uniformly from the buffer;
* ``replay_targets="all"``: every target (the positive shots and the
  expert's) goes to the buffer, and ``replay_steps`` steps follow every
  online update;
* ``replay_targets="expert"``: only the expert's targets go to the buffer,
  and ``replay_steps`` steps follow each of them (the online steps on
  positive shots stay as they are).

Each replay step is one back-propagation step on ``replay_batch`` samples
drawn uniformly from the buffer (their squared errors summed, as
``Learner.step`` does for a batch). Why: the online targets come in game
order, many in a row from nearly the same table, and one pass over them in
that order forgets what earlier tables taught (measured in docs/players.md).
Why "expert": a positive
target of a confident player is its own output plus a little noise, which
teaches it little; replaying it dilutes the expert's corrections.

Optional mirrors (``symmetry=True``, ``encodings.symmetry``): every target is
learned together with its three mirror images through the table's centre
lines (one step on the four, their errors summed), and all four go to the
replay buffer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..encodings import Balls, with_mirrors
from .config import METHODS, REPLAY_TARGETS, NetworkPlayerConfig
from .expert import Expert, make_expert

__all__ = ["METHODS", "REPLAY_TARGETS", "target_source", "Update", "Reinforcement"]


def target_source(method: str, reward: float) -> str | None:
    """Where the training target for a shot with score ``reward`` comes from:
    ``"played"`` (the shot itself), ``"expert"`` (the expert's shot) or None
    (no update)."""
    if method not in METHODS:
        raise ValueError(f"unknown reinforcement method {method!r}; known: {', '.join(METHODS)}")
    if reward > 0:
        return "played"
    if method == "negative" and reward < 0:
        return "expert"
    if method == "negative-neutral" and reward <= 0:
        return "expert"
    return None


@dataclass
class Update:
    """What learning did with one shot: target source (or None), the squared
    error before the step (NaN without a step; summed over the four samples
    with mirrors), replay steps taken, and the player's confidence after it
    (NaN where the player has none)."""

    source: str | None
    loss: float
    replayed: int = 0
    confidence: float = float("nan")


class Reinforcement:
    """Applies one of ``METHODS`` to a ``Learner``, one shot at a time."""

    def __init__(self, learner, method: str = "positive", *, expert: Expert | None = None,
                 action_encoding: str = "vector", replay_size: int = 0, replay_steps: int = 1,
                 replay_targets: str = "positive", replay_batch: int = 1,
                 symmetry: bool = False, observation_encoding: str = "tuples",
                 rng: np.random.Generator | None = None):
        if method not in METHODS:
            raise ValueError(f"unknown reinforcement method {method!r}; known: {', '.join(METHODS)}")
        if replay_size < 0 or replay_steps < 0:
            raise ValueError("replay size and replay steps must be >= 0")
        if replay_targets not in REPLAY_TARGETS:
            raise ValueError(f"unknown replay targets {replay_targets!r}; known: {', '.join(REPLAY_TARGETS)}")
        if replay_batch < 1:
            raise ValueError("replay batch must be >= 1 sample")
        self.learner = learner
        self.method = method
        self.expert = expert if expert is not None else Expert()
        self.action_encoding = action_encoding
        self.replay_size = int(replay_size)
        self.replay_steps = int(replay_steps)
        self.replay_targets = replay_targets
        self.replay_batch = int(replay_batch)
        self.symmetry = bool(symmetry)
        self.observation_encoding = observation_encoding
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.expert_calls = 0
        n_in, n_out = learner.config.input_size, learner.config.output_size
        self._replay_obs = np.zeros((self.replay_size, n_in), dtype=np.float32)
        self._replay_target = np.zeros((self.replay_size, n_out), dtype=np.float32)
        self.replay_count = 0  # positives ever stored

    @classmethod
    def from_config(cls, learner, config: NetworkPlayerConfig, rng: np.random.Generator | None = None
                    ) -> "Reinforcement":
        """The scheme, replay and expert a network player's configuration names."""
        r = config.reinforcement
        return cls(learner, r.method, expert=make_expert(config.expert, config.max_speed, config.table),
                   action_encoding=config.action, replay_size=r.replay_size, replay_steps=r.replay_steps,
                   replay_targets=r.replay_targets, replay_batch=r.replay_batch, symmetry=r.symmetry,
                   observation_encoding=config.observation, rng=rng)

    def expert_targets(self, rewards, balls) -> dict[int, np.ndarray]:
        """The expert's targets of the shots among ``rewards`` that the scheme
        sends to it, asked in one batch: {row: target}. (A planner teacher
        decides many tables at once far faster than one by one.)"""
        rows = [i for i, r in enumerate(np.asarray(rewards, dtype=np.float64).tolist())
                if target_source(self.method, r) == "expert"]
        if not rows:
            return {}
        if balls is None:
            raise ValueError("negative reinforcement needs the ball positions of the state the shot was played in")
        targets = self.expert.actions([balls[i] for i in rows], self.action_encoding)
        return dict(zip(rows, targets))

    def learn(self, obs: np.ndarray, played: np.ndarray, reward: float, balls: Balls | None,
              expert_target: np.ndarray | None = None) -> Update:
        """One shot: obs (the state it was played in), played (its action in the
        env's encoding), reward (turn score), balls (positions in that state; only
        read when the expert is asked), expert_target (the expert's target for it,
        asked already through ``expert_targets``)."""
        source = target_source(self.method, float(reward))
        if source is None:
            return Update(None, float("nan"))
        if source == "expert":
            self.expert_calls += 1
            if expert_target is not None:
                target = np.asarray(expert_target, dtype=np.float64)
            elif balls is None:
                raise ValueError("negative reinforcement needs the ball positions of the state the shot was played in")
            else:
                target = self.expert.action(balls, self.action_encoding)
        else:
            target = np.asarray(played, dtype=np.float64)
        if self.symmetry:
            samples, targets = with_mirrors(obs, target, self.observation_encoding, self.action_encoding)
        else:
            samples, targets = np.asarray(obs)[None], np.asarray(target, dtype=np.float64).reshape(1, -1)
        loss = self.learner.step(samples, targets)
        replayed = 0
        if self.replay_size > 0 and self._replays(source):
            for o, t in zip(samples, targets):
                self._store(o, t)
            replayed = self._replay()
        return Update(source, loss, replayed)

    def _replays(self, source: str) -> bool:
        """Whether a target from ``source`` ("played" or "expert") goes to the replay buffer."""
        if self.replay_targets == "all":
            return True
        return source == ("played" if self.replay_targets == "positive" else "expert")

    def _store(self, obs, target) -> None:
        k = self.replay_count % self.replay_size
        o = np.asarray(obs)
        scale = 1.0 / 255.0 if o.dtype == np.uint8 else 1.0  # as the network reads it
        self._replay_obs[k] = o.astype(np.float32).reshape(-1) * np.float32(scale)
        self._replay_target[k] = np.asarray(target, dtype=np.float32).reshape(-1)
        self.replay_count += 1

    def _replay(self) -> int:
        n = min(self.replay_count, self.replay_size)
        if n < 2:
            return 0
        for _ in range(self.replay_steps):
            j = self.rng.integers(0, n, self.replay_batch)
            self.learner.step(self._replay_obs[j], self._replay_target[j])
        return self.replay_steps

    # checkpoint support
    def replay_arrays(self) -> dict[str, np.ndarray]:
        if self.replay_size == 0:
            return {}
        return {"replay.obs": self._replay_obs, "replay.target": self._replay_target}

    def load_replay(self, arrays: dict[str, np.ndarray], count: int) -> None:
        if self.replay_size == 0:
            return
        obs, tgt = arrays.get("replay.obs"), arrays.get("replay.target")
        if obs is None or tgt is None or obs.shape != self._replay_obs.shape or tgt.shape != self._replay_target.shape:
            raise ValueError("checkpoint replay buffer does not match this run's replay size")
        self._replay_obs[...] = obs
        self._replay_target[...] = tgt
        self.replay_count = int(count)
