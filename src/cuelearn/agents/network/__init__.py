"""cuelearn.agents.network: the players that learn, each a network and its rule.

* ``mlp``: the paper's MLP and its back-propagation, compiled (``Learner``, ``load_weights``).
* ``candidates``: the candidate pots of a table and their features (``CandidateFeatures``).
* ``scorer``: the taught player's candidate scorer, numpy + Adam (``CandidateNet``).
* ``exploration``: Gaussian shot noise from rank and confidence (``Exploration``).
* ``learning``: how the networks learn, side by side: ``target_source``, ``Reinforcement``
  (the MLP), ``CandidateReinforcement`` (the scorer).
* ``player``: ``NetworkPlayer`` (plays, and learning, learns) and ``NETWORK_KINDS``, the
  registry of network kinds; ``taught``: ``TaughtPlayer``, registered as ``candidates``;
  ``rule_taught``: ``RuleTaughtPlayer``, the same scorer in nine-ball or eight-ball (``rule-candidates``).

Importing this package registers every kind (``taught`` below), so ``NetworkPlayer.from_weights``
builds whichever kind a weights file names.
"""

from .player import NETWORK_KINDS, NetworkPlayer, player_class
from .rule_taught import RuleTaughtPlayer
from .taught import TaughtPlayer

__all__ = ["NETWORK_KINDS", "NetworkPlayer", "TaughtPlayer", "RuleTaughtPlayer", "player_class"]
