"""cuelearn: learning pool players.

Layers, each importing only those below it: ``physics`` (balls, tables, time),
``game`` (the paper's rules), ``render`` (top view, pictures), ``env``
(Gymnasium), ``agents`` (players), ``experiments`` (train, evaluate, report),
``nodes`` (Zenoh graph) and ``cli``.
"""

__version__ = "0.1.0"
