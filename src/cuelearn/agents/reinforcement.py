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
rule). Optional replay (``replay_size`` > 0): every positive shot is also
kept in a ring buffer of that many past positive shots, and after each
online update on a positive shot ``replay_steps`` more one-sample steps are
taken on positives drawn uniformly from the buffer. Off by default, as in
the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .expert import Balls, Expert

__all__ = ["METHODS", "target_source", "Update", "Reinforcement"]

METHODS: tuple[str, ...] = ("positive", "negative", "negative-neutral")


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
    """What ``Reinforcement.learn`` did for one shot: target source (or None),
    the squared error before the step (NaN without a step) and replay steps taken."""

    source: str | None
    loss: float
    replayed: int = 0


class Reinforcement:
    """Applies one of ``METHODS`` to a ``Learner``, one shot at a time."""

    def __init__(self, learner, method: str = "positive", *, expert: Expert | None = None,
                 action_encoding: str = "vector", replay_size: int = 0, replay_steps: int = 1,
                 rng: np.random.Generator | None = None):
        if method not in METHODS:
            raise ValueError(f"unknown reinforcement method {method!r}; known: {', '.join(METHODS)}")
        if replay_size < 0 or replay_steps < 0:
            raise ValueError("replay size and replay steps must be >= 0")
        self.learner = learner
        self.method = method
        self.expert = expert if expert is not None else Expert()
        self.action_encoding = action_encoding
        self.replay_size = int(replay_size)
        self.replay_steps = int(replay_steps)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.expert_calls = 0
        n_in, n_out = learner.config.input_size, learner.config.output_size
        self._replay_obs = np.zeros((self.replay_size, n_in), dtype=np.float32)
        self._replay_target = np.zeros((self.replay_size, n_out), dtype=np.float32)
        self.replay_count = 0  # positives ever stored

    def learn(self, obs: np.ndarray, played: np.ndarray, reward: float, balls: Balls | None) -> Update:
        """One shot: obs (the state it was played in), played (its action in the
        env's encoding), reward (turn score), balls (positions in that state; only
        read when the expert is asked)."""
        source = target_source(self.method, float(reward))
        if source is None:
            return Update(None, float("nan"))
        if source == "expert":
            if balls is None:
                raise ValueError("negative reinforcement needs the ball positions of the state the shot was played in")
            self.expert_calls += 1
            target = self.expert.action(balls, self.action_encoding)
        else:
            target = np.asarray(played, dtype=np.float64)
        loss = self.learner.step(obs, target)
        replayed = 0
        if source == "played" and self.replay_size > 0:
            self._store(obs, target)
            replayed = self._replay()
        return Update(source, loss, replayed)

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
        for j in self.rng.integers(0, n, self.replay_steps):
            self.learner.step(self._replay_obs[j:j + 1], self._replay_target[j:j + 1])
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
