"""Shared by training and evaluation: the vector env, seeds, ball positions,
and the snapshot of a vector env's tables that makes ``--resume`` exact.

Seeds. Training resets its N tables with ``reset(seed=S)``, i.e. table i's
layout stream is seeded with ``S + i``; ``S`` must be below ``TRAIN_SEED_LIMIT``
(10^8). Evaluation seeds every game it plays explicitly with
``EVAL_SEED_BASE + S * EVAL_GAMES_PER_SEED + g`` (game g of evaluation seed
S), which is >= 10^9: the two never share a seed, so no layout stream of an
evaluation is one training used ("held-out layouts").
"""

from __future__ import annotations

import numpy as np

__all__ = ["TRAIN_SEED_LIMIT", "EVAL_SEED_BASE", "EVAL_GAMES_PER_SEED", "eval_seed", "make_vector_env",
           "balls_of_tables", "snapshot_tables", "restore_tables", "observe_tables", "done_reset"]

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


def _games(env):
    return env.unwrapped.games


def balls_of_tables(env, rows=None):
    """``Balls`` of each table of the vector env (from its games' states)."""
    from ..agents.expert import balls_from_state

    games = _games(env)
    rows = range(len(games)) if rows is None else rows
    return [balls_from_state(games[i].state, games[i].table) for i in rows]


def observe_tables(env) -> np.ndarray:
    """The current observation of every table, encoded from its game state."""
    u = env.unwrapped
    pos = np.stack([g.state.pos for g in u.games])
    motion = np.stack([g.state.motion for g in u.games])
    if u.obs_encoding.name in ("tuples", "positions"):
        return u.obs_encoding.encode_batch(pos, motion)
    return np.stack([u.obs_encoding.encode(g.state) for g in u.games])


def done_reset(env, done: np.ndarray, seeds=None) -> np.ndarray:
    """Start new games on the tables in ``done`` at once (instead of the env's
    next-step autoreset, so every step is a real shot on every table); returns
    the observations of all tables."""
    opts = {"reset_mask": np.asarray(done, dtype=bool)}
    obs, _ = env.reset(seed=seeds, options=opts)
    return obs


def snapshot_tables(env) -> tuple[dict[str, np.ndarray], list[dict]]:
    """Everything that decides the tables' future: ball states (arrays), and
    per table its layout, shot count, score and layout generator state (JSON)."""
    games = _games(env)
    arrays = {
        "env.pos": np.stack([g.state.pos for g in games]),
        "env.vel": np.stack([g.state.vel for g in games]),
        "env.spin": np.stack([g.state.spin for g in games]),
        "env.motion": np.stack([g.state.motion for g in games]),
        "env.pocket": np.stack([g.state.pocket for g in games]),
    }
    rngs = env.unwrapped.sub_np_random
    tables = []
    for i, g in enumerate(games):
        tables.append({
            "layout": g.layout.to_dict(),
            "shots": int(g.shots),
            "total": float(g.total),
            "rng": rngs[i].bit_generator.state if rngs[i] is not None else None,
        })
    return arrays, tables


def restore_tables(env, arrays: dict[str, np.ndarray], tables: list[dict]) -> None:
    """Put a vector env (already reset once) back into a snapshot's state."""
    from ..game import parse_layout
    from ..physics import BallState

    games = _games(env)
    if len(tables) != len(games):
        raise ValueError(f"the checkpoint has {len(tables)} tables but the env has {len(games)}")
    rngs = env.unwrapped.sub_np_random
    for i, (g, t) in enumerate(zip(games, tables)):
        g.reset(layout=parse_layout(t["layout"]))
        g.state = BallState(g.state.ids, arrays["env.pos"][i].copy(), arrays["env.vel"][i].copy(),
                            arrays["env.spin"][i].copy(), arrays["env.motion"][i].astype(np.int64),
                            arrays["env.pocket"][i].astype(np.int64))
        g.shots = int(t["shots"])
        g.total = float(t["total"])
        if t["rng"] is not None:
            rngs[i].bit_generator.state = t["rng"]
