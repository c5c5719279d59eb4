"""cuelearn.nodes: the paper's node graph over Zenoh (section 2.3, Fig. 3).

* ``contract``: the single place naming keys (``cuelearn/<table>/balls|top_view|score|shot|reset``)
  and payload fields, with encoders and strict decoders (no zenoh; the ball ids are the game's).
* ``config``: Zenoh configuration (peer mode on loopback, multicast scouting off by default;
  endpoints or a JSON5 file for real deployments).
* ``sim_node``: ``SimNode`` serves one or several tables of ``cuelearn.game``; ``TableCore``
  is one table's game and messages without networking.
* ``player_node``: ``PlayerNode`` plays several tables at once through the graph with a
  ``brain.PlayerBrain`` (any player of ``agents.load_player``, learning or not), and
  ``TableClient`` / ``request`` for simple blocking clients.

The contract is documented in ``docs/nodes.md``. Importing this package imports neither
zenoh nor torch; the modules that need them import them where they are used.
"""

from .contract import BALL_IDS, ContractError, ResetRequest, ShotRequest

__all__ = ["BALL_IDS", "ContractError", "ResetRequest", "ShotRequest"]
