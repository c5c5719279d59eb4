"""cuelearn.agents: the paper's players.

* ``network``: the paper's sigmoid MLP (75 -> 150 -> 100 -> 20 -> 3) and its
  per-sample back-propagation with momentum (``NetworkConfig``, ``Learner``).
* ``exploration``: Gaussian shot noise with a rank spread and a
  confidence-scaled exploration spread (``Exploration``).
* ``expert``: the paper's simple expert, aiming the white straight at a red
  (``Expert``, ``Balls`` and the readers of ball positions).
* ``players``: ``RandomPlayer``, ``ExpertPlayer``, ``NetworkPlayer``.
* ``reinforcement``: positive / negative / negative-neutral (``Reinforcement``).
* ``checkpoint``: safetensors weights and checkpoints with JSON metadata.
* ``actions``: shots <-> the env's action encodings.

The torch-dependent names (``NetworkConfig``, ``Learner``, ``MLP``) load on
first use, so importing this package does not import torch.
"""

from .actions import ACTION_ENCODINGS, decode_actions, encode_shots
from .exploration import Exploration
from .expert import Balls, Expert, ExpertShot, balls_from_info, balls_from_observation, balls_from_state
from .players import ExpertPlayer, NetworkPlayer, Player, RandomPlayer
from .reinforcement import METHODS, Reinforcement, target_source

__all__ = [
    "ACTION_ENCODINGS", "decode_actions", "encode_shots", "Exploration", "Balls", "Expert", "ExpertShot",
    "balls_from_info", "balls_from_observation", "balls_from_state", "ExpertPlayer", "NetworkPlayer", "Player",
    "RandomPlayer", "METHODS", "Reinforcement", "target_source", "NetworkConfig", "Learner", "MLP",
]


def __getattr__(name):
    if name in ("NetworkConfig", "Learner", "MLP"):
        from . import network
        return getattr(network, name)
    raise AttributeError(f"module 'cuelearn.agents' has no attribute {name!r}")
