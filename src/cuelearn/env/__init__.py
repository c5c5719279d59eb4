"""cuelearn.env: the paper's game as Gymnasium environments.

>>> import gymnasium, cuelearn.env
>>> env = gymnasium.make("cuelearn/Pool-v0", observation="tuples", action="vector")
>>> obs, info = env.reset(seed=0)
>>> obs.shape
(75,)

``PoolEnv`` (single), ``PoolVectorEnv`` (native vector env, one
``simulate_batch`` per step; its tables' state by ``get_state`` /
``set_state``) and the registration (``registration``); the encodings live in
``cuelearn.encodings``. Importing this package registers
``cuelearn/Pool-v0``.
"""

from .pool_env import PoolEnv
from .registration import ENV_ID, register_envs
from .vector_env import PoolVectorEnv

register_envs()

__all__ = ["PoolEnv", "PoolVectorEnv", "ENV_ID", "register_envs"]
