"""cuelearn.agents: the players.

* ``players``: the one interface (``Player.act`` / ``observe``, ``Transition``),
  ``RandomPlayer``, ``ExpertPlayer``.
* ``network_player``: ``NetworkPlayer``, the paper's network that plays and learns.
* ``loader``: ``load_player(spec)``, the one way commands build players.
* ``config``: the typed configurations (``NetworkPlayerConfig`` and its sections).
* ``network``: the paper's MLP and its back-propagation, compiled (``Learner``).
* ``exploration``: Gaussian shot noise from rank and confidence (``Exploration``).
* ``expert``: the paper's expert (``Expert``).
* ``reinforcement``: positive / negative / negative-neutral (``Reinforcement``).
* ``run_folder``: a run's files (``RunFolder``); ``checkpoint``: safetensors + JSON.

``NetworkPlayer`` and ``Learner`` load on first use (they compile the network's loops).
"""

from .config import METHODS, NetworkPlayerConfig
from .exploration import Exploration
from .expert import Expert, ExpertShot
from .loader import PLAYERS, SpecError, load_player, parse_spec
from .players import ExpertPlayer, Player, RandomPlayer, Transition
from .reinforcement import Reinforcement, Update, target_source
from .run_folder import RunError, RunFolder

__all__ = [
    "METHODS", "NetworkPlayerConfig", "Exploration", "Expert", "ExpertShot", "PLAYERS", "SpecError", "load_player",
    "parse_spec", "ExpertPlayer", "Player", "RandomPlayer", "Transition", "Reinforcement", "Update",
    "target_source", "RunError", "RunFolder", "NetworkPlayer", "Learner",
]


def __getattr__(name):
    if name == "NetworkPlayer":
        from .network_player import NetworkPlayer

        return NetworkPlayer
    if name == "Learner":
        from .network import Learner

        return Learner
    raise AttributeError(f"module 'cuelearn.agents' has no attribute {name!r}")
