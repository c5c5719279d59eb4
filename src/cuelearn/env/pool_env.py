"""``cuelearn/Pool-v0``: the paper's game as a Gymnasium environment.

One episode is one game (``cuelearn.game.PoolGame``); one step is one turn.

* ``observation``: ``tuples`` (default), ``positions``, ``gray``, ``bgr``;
  ``action``: ``vector`` (default), ``angle`` (see ``encodings``).
* reward: the paper's score of the turn (+10 per red potted, +0.5 for a red
  hit with nothing potted, -8 for the white potted).
* terminated: every red is potted. truncated: ``max_shots`` turns played.
* ``layout``: ``"rack"`` (default), ``"random"`` (drawn from the env's
  ``np_random``, so ``reset(seed=s)`` is reproducible), a ``Layout`` or a
  layout file path; ``reset(options={"layout": ...})`` overrides it for one
  episode.
* ``info`` after a step: ``shot``, ``first_hit`` (id or None), ``hit_red``,
  ``potted`` (tuple of red ids), ``potted_pockets`` (their pockets),
  ``white_potted``, ``white_pocket``, ``cushion_hits``, ``reds_left``,
  ``total``, ``power``, ``angle`` (radians, as played) and
  ``action_clipped``. After a reset: ``shot`` (0), ``reds_left``, ``total``.
* ``render_mode="rgb_array"``: ``render()`` returns an RGB uint8 picture
  (antialiased, ``render_width`` px wide; the ``bgr`` observation is the
  paper's BGR view, ``render`` follows Gymnasium's RGB convention).

Bad actions: NaN or infinite values raise ``ValueError``; values outside
[0, 1] are clipped, with ``info["action_clipped"] = True``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..game import LAYOUT_NAMES, PoolGame, TurnOutcome, layout_from_spec, random_layout
from ..game.layout import Layout
from ..physics import BallParams
from ..encodings import ACTIONS, OBSERVATIONS, ActionEncoding, ObservationEncoding

__all__ = ["PoolEnv", "step_info", "reset_info", "resolve_layout"]

METADATA = {"render_modes": ["rgb_array"], "render_fps": 30}


def resolve_layout(spec, table, np_random: np.random.Generator, params: BallParams = BallParams()) -> Layout:
    """The layout of a new episode: ``"random"`` draws from ``np_random``."""
    if isinstance(spec, str) and spec == "random":
        return random_layout(np_random, table, params=params)
    return layout_from_spec(spec, table, params=params)


def step_info(outcome: TurnOutcome, power: float, angle: float, clipped: bool) -> dict[str, Any]:
    """The ``info`` dict of a step. (The vector env builds the same values as
    arrays over its tables, ``PoolVectorEnv._play``; a change here needs one
    there, which ``tests/test_env.py`` would catch.)"""
    return {
        "shot": outcome.shot,
        "first_hit": outcome.first_hit,
        "hit_red": outcome.hit_red,
        "potted": tuple(outcome.potted),
        "potted_pockets": tuple(outcome.potted.values()),
        "white_potted": outcome.white_potted,
        "white_pocket": outcome.white_pocket,
        "cushion_hits": outcome.cushion_hits,
        "reds_left": outcome.reds_left,
        "total": float(outcome.total),
        "power": float(power),
        "angle": float(angle),
        "action_clipped": bool(clipped),
    }


def reset_info(game: PoolGame) -> dict[str, Any]:
    """The ``info`` dict of a reset."""
    return {"shot": 0, "reds_left": game.reds_left, "total": 0.0}


class PoolEnv(gym.Env):
    """The paper's game, one turn per step (see the module docstring)."""

    metadata = METADATA

    def __init__(self, observation: str = "tuples", action: str = "vector", table: str = "pool-7ft",
                 max_shots: int = 300, layout="rack", render_mode: str | None = None, max_speed: float = 6.0,
                 render_width: int = 512, symmetric_actions: bool = False):
        if observation not in OBSERVATIONS:
            raise ValueError(f"unknown observation {observation!r}; choose one of {', '.join(OBSERVATIONS)}")
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}; choose one of {', '.join(ACTIONS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render_mode {render_mode!r}; use 'rgb_array' or None")
        self.game = PoolGame(table, "rack", max_shots=max_shots, max_speed=max_speed)
        # a file layout is read once here, so a bad file fails at construction
        self.layout = layout if (isinstance(layout, str) and layout in LAYOUT_NAMES) \
            else layout_from_spec(layout, self.game.table)
        self.obs_encoding = ObservationEncoding(observation, self.game.table)
        self.act_encoding = ActionEncoding(action, symmetric=symmetric_actions)
        self.observation_space = self.obs_encoding.space
        self.action_space = self.act_encoding.space
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self._view = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        spec = (options or {}).get("layout", self.layout)
        self.game.reset(layout=resolve_layout(spec, self.game.table, self.np_random, self.game.params))
        return self.obs_encoding.encode(self.game.state), reset_info(self.game)

    def step(self, action):
        power, angle, clipped = self.act_encoding.decode(action)
        if self.game.game_over:
            raise RuntimeError("the episode is over (terminated or truncated); call reset()")
        outcome = self.game.play(power, angle)
        obs = self.obs_encoding.encode(self.game.state)
        return obs, outcome.reward, outcome.terminated, outcome.truncated, step_info(outcome, power, angle, clipped)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._view is None:
            from ..render import TopView

            self._view = TopView(self.game.table, self.render_width, antialias=True)
        return self._view.render_rgb(self.game.state)
