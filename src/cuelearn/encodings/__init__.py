"""cuelearn.encodings: what players read and write, below both ``env`` and ``agents``.

* ``observations``: the paper's input encodings (``OBSERVATIONS``, ``ObservationEncoding``).
* ``actions``: the output encodings (``ACTIONS``, ``encode_shots``, ``decode_actions``,
  ``ActionEncoding`` for the env's side).
* ``balls``: ball positions of a table (``Balls``) from states, arrays, observations, infos.
* ``symmetry``: the table's mirror images of observations and actions.
"""

from .actions import ACTIONS, VECTOR_RADIUS, ActionEncoding, action_size, decode_actions, encode_shots
from .balls import Balls, balls_from_arrays, balls_from_info, balls_from_observation, balls_from_state
from .observations import OBSERVATIONS, ObservationEncoding, observation_size
from .symmetry import MIRRORS, mirror_actions, mirror_observations, with_mirrors

__all__ = [
    "ACTIONS", "VECTOR_RADIUS", "ActionEncoding", "action_size", "decode_actions", "encode_shots",
    "Balls", "balls_from_arrays", "balls_from_info", "balls_from_observation", "balls_from_state",
    "OBSERVATIONS", "ObservationEncoding", "observation_size", "MIRRORS", "mirror_actions",
    "mirror_observations", "with_mirrors",
]
