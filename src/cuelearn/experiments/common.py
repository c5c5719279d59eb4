"""Shared by training and evaluation: the vector env and the seeds.

Seeds. Training resets its N tables with ``reset(seed=S)``, i.e. table i's
layout stream is seeded with ``S + i``; ``S`` must be below ``TRAIN_SEED_LIMIT``
(10^8). Evaluation seeds every game it plays explicitly with
``EVAL_SEED_BASE + S * EVAL_GAMES_PER_SEED + g`` (game g of evaluation seed
S), which is >= 10^9: the two never share a seed, so no layout stream of an
evaluation is one training used ("held-out layouts").
"""

from __future__ import annotations

import numpy as np

__all__ = ["TRAIN_SEED_LIMIT", "EVAL_SEED_BASE", "EVAL_GAMES_PER_SEED", "eval_seed", "make_vector_env"]

TRAIN_SEED_LIMIT = 10 ** 8
EVAL_SEED_BASE = 10 ** 9
EVAL_GAMES_PER_SEED = 10 ** 6


def eval_seed(seed: int, game: int) -> int:
    """The layout seed of evaluation game ``game`` under evaluation seed ``seed``."""
    if not (0 <= int(seed) < 10 ** 3 and 0 <= int(game) < EVAL_GAMES_PER_SEED):
        raise ValueError("evaluation seed must be in [0, 1000) and at most 10^6 games per seed")
    return EVAL_SEED_BASE + int(seed) * EVAL_GAMES_PER_SEED + int(game)


def make_vector_env(num_envs: int, observation: str = "tuples", action: str = "vector", table: str = "pool-7ft",
                    max_shots: int = 300, layout="rack", max_speed: float = 6.0):
    """The native vector env (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``)."""
    import gymnasium as gym

    import cuelearn.env  # noqa: F401  (registers the env)

    env = gym.make_vec("cuelearn/Pool-v0", num_envs=int(num_envs), vectorization_mode="vector_entry_point",
                       observation=observation, action=action, table=table, max_shots=int(max_shots),
                       layout=layout, max_speed=float(max_speed))
    return env
