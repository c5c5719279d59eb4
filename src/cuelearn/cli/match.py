"""``cuelearn match``: two players play frames of the two-player game.

    cuelearn match A B --frames N --seed S [--tables T] [--json]

A and B are player specs of the one loader (docs/players.md). Frames run side
by side on ``--tables`` tables; frame k is broken by A when k is even. Prints
A's wins, draws and losses, A's score with its 95% interval (bootstrap over
frames), the mean points per frame of each and the shots per frame; with
``--json`` one object ``{"a", "b", "frames", "wins", "draws", "losses",
"score": {"mean", "ci95"}, "points_a", "points_b", "shots_per_frame", ...}``
(wins, draws and losses are A's; ``--records`` adds one record per frame).
"""

from __future__ import annotations

import argparse

from .arguments import seed


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("a", metavar="A", help="player A's spec (breaks the even frames)")
    p.add_argument("b", metavar="B", help="player B's spec")
    p.add_argument("--frames", type=int, default=64, help="frames to play (default 64)")
    p.add_argument("--seed", type=seed, default=0, help="the match's seed, 0..2^32-1 (default 0)")
    p.add_argument("--tables", type=int, default=16, help="frames played side by side, 1-1024 (default 16)")
    p.add_argument("--max-shots", type=int, default=300, help="shots of both players that end a frame (default 300)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--records", action="store_true", help="with --json: one record per frame as well")
    p.add_argument("--no-progress", action="store_true")


def check_common(args) -> None:
    """The checks ``match`` and ``ladder`` share (one sentence each)."""
    from cuelearn.cli.main import UserError

    if not 1 <= args.tables <= 1024:
        raise UserError(f"--tables must be in 1..1024, got {args.tables}")
    if not 1 <= args.max_shots <= 100_000:
        raise UserError(f"--max-shots must be in 1..100000, got {args.max_shots}")


def load_all(specs):
    """Every spec loaded once, before anything is played; a bad one is a UserError."""
    from cuelearn.cli.main import UserError

    from ..agents import SpecError, load_player

    try:
        return [load_player(s) for s in specs]
    except SpecError as exc:
        raise UserError(str(exc)) from None


def run(args) -> int:
    import json

    from cuelearn.cli.main import UserError

    from ..experiments.match import play_match

    check_common(args)
    if args.frames < 1:
        raise UserError(f"--frames must be at least 1, got {args.frames}")
    a, b = load_all([args.a, args.b])
    res = play_match(a, b, frames=args.frames, seed=args.seed, tables=args.tables, max_shots=args.max_shots,
                     name_a=args.a, name_b=args.b, progress=not (args.no_progress or args.json))
    if args.json:
        print(json.dumps(res.to_json(records=args.records), sort_keys=True))
        return 0
    lo, hi = res.score["ci95"]
    print(f"{args.a} v {args.b}: {res.frames} frames (seed {args.seed}), {res.seconds:.1f} s")
    print(f"  {args.a}: {res.wins} won, {res.draws} drawn, {res.losses} lost; score {res.score['mean']:.3f} "
          f"[{lo:.3f}, {hi:.3f}] (95% CI, bootstrap over frames)")
    print(f"  points per frame: {res.points_a:.1f} ({args.a}) v {res.points_b:.1f} ({args.b}); "
          f"{res.shots_per_frame:.1f} shots per frame")
    return 0
