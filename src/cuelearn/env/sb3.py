"""The native vector env as a Stable-Baselines3 ``VecEnv`` (the ``sb3`` extra).

    from cuelearn.env.sb3 import PoolSB3VecEnv
    venv = PoolSB3VecEnv(num_envs=16, layout="random", symmetric_actions=True)
    model = stable_baselines3.PPO("MlpPolicy", venv).learn(100_000)

SB3 wraps Gymnasium envs in its own ``DummyVecEnv`` (one env after another in
Python); this adapter hands it ``PoolVectorEnv`` instead, which steps every
table with one ``simulate_batch`` call. It speaks SB3's protocol:
``reset() -> obs``; ``step_wait() -> (obs, rewards, dones, infos)`` with the
episode restarted at once on a table whose game ended (its last observation in
``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]``
when it ended at the shot limit), and ``seed``, ``get_attr``, ``set_attr``,
``env_method``, ``env_is_wrapped``. Keyword arguments are the env's
(``observation``, ``action``, ``layout``, ``max_shots``, ``symmetric_actions``, ...).
Importing this module imports stable_baselines3.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from .vector_env import PoolVectorEnv

__all__ = ["PoolSB3VecEnv"]


class PoolSB3VecEnv(VecEnv):
    """``PoolVectorEnv`` under SB3's ``VecEnv`` protocol (module docstring)."""

    def __init__(self, num_envs: int = 16, seed: int | None = None, **env_kwargs):
        self.env = PoolVectorEnv(num_envs=num_envs, **env_kwargs)
        super().__init__(num_envs, self.env.single_observation_space, self.env.single_action_space)
        self._seed = seed
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seed = self._seed
        self._seed = None  # seeds once; later resets continue the tables' own streams
        obs, _ = self.env.reset(seed=seed)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

    def step_wait(self):
        obs, rewards, terms, truncs, info = self.env.step(self._actions)
        done = np.asarray(terms) | np.asarray(truncs)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(truncs[i] and not terms[i])
        if done.any():  # SB3's VecEnvs restart a finished episode at once
            obs, _ = self.env.reset(options={"reset_mask": done})
        return obs, np.asarray(rewards, dtype=np.float32), done, infos

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.env, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self.env, method_name)(*method_args, **method_kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray]:
        frames = self.env.render()
        return list(frames) if frames is not None else []

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
