"""Collision models, one module per model, each citing its source.

Models are chosen by name (``BALL_BALL_MODELS``, ``CUSHION_MODELS``); the
compiled engine receives the integer code.
"""

BALL_BALL_MODELS = {"frictionless-elastic": 0, "frictional-inelastic": 1}
CUSHION_MODELS = {"han-2005": 0}
DEFAULT_BALL_BALL = "frictional-inelastic"
DEFAULT_CUSHION = "han-2005"
