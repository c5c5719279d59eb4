"""cuelearn.play: play the project's players in a browser (``cuelearn play``).

A FastAPI app (``server.create_app``) serves one page (``static/``: plain
HTML, JS and CSS, no build step) and a WebSocket ``/ws`` whose JSON messages
are the whole game (``protocol``: the one place that reads and writes them;
docs/play.md). Each connection plays two-player frames of ``game.frame``
(``session.GameSession``: the human is player A, the AI player B) against an
opponent of ``opponents.Hub``: any loader spec on offer, the ``adaptive``
opponent (an ``agents.AdaptivePlayer`` per player name, over the shipped
ladder) or the ``learner``, a network that goes on learning while it plays
(``learner.LearnerStore``: its weights and checkpoint in the data folder,
written after every shot it learns from).

Layer: imports physics, game, render, encodings, agents and configs; only
``cli.play`` imports it.
"""

from .protocol import MAX_MESSAGE_BYTES, ProtocolError

__all__ = ["MAX_MESSAGE_BYTES", "ProtocolError"]
