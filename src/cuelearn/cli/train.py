"""``cuelearn train``: train the paper's network by positive or negative reinforcement.

    cuelearn train --method positive|negative|negative-neutral --shots N --seed S --out runs/NAME
    cuelearn train --resume --out runs/NAME [--shots N]

Writes weights (``model.safetensors``), config and metadata (JSON), a per-shot
log (``shots.csv``), a per-game summary (``games.csv``) and plots into the run
folder; checkpoints every ``--checkpoint-every`` shots, so a kill loses at
most those shots and ``--resume`` continues the run.
"""

from __future__ import annotations

import argparse

METHODS = ("positive", "negative", "negative-neutral")


def _hidden(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"hidden sizes must be integers separated by commas, got {text!r}")
    if not sizes or any(s < 1 for s in sizes):
        raise argparse.ArgumentTypeError(f"hidden sizes must be positive integers, got {text!r}")
    return sizes


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", choices=METHODS, default="positive", help="reinforcement scheme (default positive)")
    p.add_argument("--shots", type=int, default=None,
                   help="shots to train for (default 5000; with --resume: a new total, default the run's own)")
    p.add_argument("--seed", type=int, default=0, help="training seed: network, noise and layouts (default 0)")
    p.add_argument("--out", required=True, help="run folder, e.g. runs/NAME")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--num-envs", type=int, default=16, help="tables played side by side (default 16)")
    p.add_argument("--observation", choices=("tuples", "positions", "gray", "bgr"), default="tuples")
    p.add_argument("--action", choices=("vector", "angle"), default="vector")
    p.add_argument("--layout", choices=("random", "rack"), default="random",
                   help="how each game starts: seeded random layouts (default) or the rack")
    p.add_argument("--table", default="pool-7ft")
    p.add_argument("--max-shots", type=int, default=300, help="shot limit of a game (default 300)")
    p.add_argument("--hidden", type=_hidden, default=(150, 100, 20), help="hidden layer sizes (default 150,100,20)")
    p.add_argument("--learning-rate", type=float, default=0.2, help="eta (paper: 0.2-0.8; default 0.2)")
    p.add_argument("--momentum", type=float, default=0.6, help="alpha (paper: 0.6-1; default 0.6)")
    p.add_argument("--activation", choices=("sigmoid", "tanh"), default="sigmoid",
                   help="hidden-layer activation: the paper's sigmoid (default) or tanh")
    p.add_argument("--rank", type=float, default=0.0, help="skill spread in tournament-noise units (default 0)")
    p.add_argument("--target-success", type=float, default=0.2,
                   help="success rate at which confidence stops growing (default 0.2)")
    p.add_argument("--replay", type=int, default=0, help="replay buffer of past positive shots (default 0: off)")
    p.add_argument("--replay-steps", type=int, default=1,
                   help="replay steps after each stored target (default 1)")
    p.add_argument("--arrive-speed", type=float, default=1.0,
                   help="the expert's speed (m/s) of the white at its red (default 1)")
    p.add_argument("--expert-any-red", action="store_true",
                   help="the expert aims at the first red on the table even when another ball is in the way "
                        "(default: the first red with a clear path)")
    p.add_argument("--replay-targets", choices=("positive", "all"), default="positive",
                   help="what the replay buffer keeps: positive shots (default) or every target, the expert's too")
    p.add_argument("--symmetry", action="store_true",
                   help="learn every target with its three mirror images through the table's centre lines")
    p.add_argument("--replay-batch", type=int, default=1, help="samples per replay step (default 1)")
    p.add_argument("--checkpoint-every", type=int, default=500, help="shots between checkpoints (default 500)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the run's metadata as one JSON object")


def run(args) -> int:
    import json
    from pathlib import Path

    from cuelearn.cli.main import UserError

    from ..experiments.train import TrainConfig, Trainer

    out = Path(args.out)
    try:
        if args.resume:
            trainer = Trainer(TrainConfig(), out, resume=True, shots=args.shots)
        else:
            if (out / "checkpoint.safetensors").exists():
                raise UserError(f"{out} already holds a training run; add --resume to continue it or choose another --out")
            cfg = TrainConfig(method=args.method, shots=5000 if args.shots is None else args.shots, seed=args.seed, num_envs=args.num_envs,
                              observation=args.observation, action=args.action, layout=args.layout,
                              table=args.table, max_shots=args.max_shots, hidden=args.hidden,
                              learning_rate=args.learning_rate, momentum=args.momentum, activation=args.activation,
                              rank=args.rank, arrive_speed=args.arrive_speed,
                              expert_prefer_clear=not args.expert_any_red,
                              target_success=args.target_success, replay_size=args.replay,
                              replay_steps=args.replay_steps, replay_targets=args.replay_targets,
                              replay_batch=args.replay_batch, symmetry=args.symmetry, checkpoint_every=args.checkpoint_every)
            trainer = Trainer(cfg, out)
    except FileNotFoundError as exc:
        raise UserError(f"{exc}; start it without --resume") from None
    except (ValueError, FileExistsError) as exc:
        raise UserError(str(exc)) from None
    meta = trainer.run(progress=not args.no_progress)
    if args.json:
        print(json.dumps(meta, sort_keys=True))
    else:
        s = meta.get("summary") or {}
        state = "interrupted" if meta["interrupted"] else ("finished" if meta["finished"] else "stopped")
        print(f"{state}: {meta['shots']} shots, {meta['games']} games, {meta['shots_per_s']} shots/s; "
              f"reward {s.get('mean_reward', float('nan')):+.3f}/shot, white potted "
              f"{100 * s.get('white_potted_rate', float('nan')):.1f}%, confidence {meta['confidence']:.2f}")
        print(f"run folder: {out}")
        if not meta["finished"]:
            print(f"continue with: cuelearn train --resume --out {out}")
    return 130 if meta["interrupted"] else 0

