"""cuelearn.render: the paper's 256x128 top view, PNG pictures, shot and game animations.

>>> from cuelearn.render import TopView
>>> from cuelearn.game import rack_layout
>>> TopView("pool-7ft").render(rack_layout().to_state()).shape   # BGR uint8
(128, 256, 3)

Orientation, palette and speed: see ``topview``; animations: ``animate``.
"""

from .animate import (EncoderUnavailable, animate_game, animate_shot, game_frames, mp4_available, save_animation,
                      shot_frames)
from .topview import PALETTE, PAPER_HEIGHT, PAPER_WIDTH, RED_BGR, WHITE_BGR, TopView, to_gray

__all__ = ["TopView", "to_gray", "PALETTE", "PAPER_WIDTH", "PAPER_HEIGHT", "RED_BGR", "WHITE_BGR",
           "EncoderUnavailable", "mp4_available", "shot_frames", "game_frames", "save_animation",
           "animate_shot", "animate_game", "save_png"]


def save_png(state, path, table="pool-7ft", width: int = 1024, antialias: bool = True) -> None:
    """Write a picture of ``state`` (a BallState) as a PNG ``width`` pixels wide."""
    TopView(table, width, antialias=antialias).save_png(state, path)
