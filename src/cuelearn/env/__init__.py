"""cuelearn.env: the paper's game as Gymnasium environments.

>>> import gymnasium, cuelearn.env
>>> env = gymnasium.make("cuelearn/Pool-v0", observation="tuples", action="vector")
>>> obs, info = env.reset(seed=0)
>>> obs.shape
(75,)

``PoolEnv`` (single), ``PoolVectorEnv`` (native vector env, one
``simulate_batch`` per step), the encodings (``encodings``) and the
registration (``registration``). Importing this package registers
``cuelearn/Pool-v0``.
"""

from .encodings import ACTIONS, OBSERVATIONS, ActionEncoding, ObservationEncoding, make_action, make_observation
from .pool_env import PoolEnv
from .registration import ENV_ID, register_envs
from .vector_env import PoolVectorEnv

register_envs()

__all__ = ["PoolEnv", "PoolVectorEnv", "ObservationEncoding", "ActionEncoding", "make_observation", "make_action",
           "OBSERVATIONS", "ACTIONS", "ENV_ID", "register_envs"]
