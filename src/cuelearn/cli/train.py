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


# Flags that set a TrainConfig field: (flag, field, type or None for a switch,
# help). Their argparse default is None, so only the flags given override the
# preset (``--preset``, default "paper": the TrainConfig defaults).
_CONFIG_FLAGS: tuple[tuple[str, str, object, str], ...] = (
    ("--method", "method", METHODS, "reinforcement scheme (paper preset: positive)"),
    ("--seed", "seed", int, "training seed: network, noise and layouts (default 0)"),
    ("--num-envs", "num_envs", int, "tables played side by side (default 16)"),
    ("--observation", "observation", ("tuples", "positions", "gray", "bgr"), "input encoding (default tuples)"),
    ("--action", "action", ("vector", "angle"), "output encoding (default vector)"),
    ("--layout", "layout", ("random", "rack"), "how each game starts: seeded random layouts (default) or the rack"),
    ("--table", "table", str, "table preset (default pool-7ft)"),
    ("--max-shots", "max_shots", int, "shot limit of a game (default 300)"),
    ("--hidden", "hidden", _hidden, "hidden layer sizes (default 150,100,20)"),
    ("--learning-rate", "learning_rate", float, "eta (paper: 0.2-0.8; paper preset 0.2, cuelearn 0.02)"),
    ("--momentum", "momentum", float, "alpha (paper: 0.6-1; default 0.6)"),
    ("--activation", "activation", ("sigmoid", "tanh"), "hidden-layer activation (paper preset: sigmoid)"),
    ("--rank", "rank", float, "skill spread in tournament-noise units (default 0)"),
    ("--target-success", "target_success", float, "success rate at which confidence stops growing (default 0.2)"),
    ("--confidence-step", "confidence_step", float, "confidence change per shot (paper preset 0.01, cuelearn 0.05)"),
    ("--arrive-speed", "arrive_speed", float, "the expert's speed (m/s) of the white at its red "
                                              "(paper preset 1, cuelearn 0.5)"),
    ("--expert-any-red", "expert_prefer_clear", None, "the expert aims at the first red on the table even when "
                                                      "another ball is in the way (cuelearn preset)"),
    ("--replay", "replay_size", int, "replay buffer size (default 0: off)"),
    ("--replay-steps", "replay_steps", int, "replay steps after each stored target (default 1)"),
    ("--replay-targets", "replay_targets", ("positive", "all", "expert"),
     "what the replay buffer keeps: positive shots (paper preset), every target, or the expert's (cuelearn)"),
    ("--replay-batch", "replay_batch", int, "samples per replay step (paper preset 1, cuelearn 32)"),
    ("--symmetry", "symmetry", None, "learn every target with its three mirror images through the table's "
                                     "centre lines (cuelearn preset)"),
    ("--checkpoint-every", "checkpoint_every", int, "shots between checkpoints (default 500)"),
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..experiments.train import PRESETS

    p.add_argument("--preset", choices=tuple(PRESETS), default="paper",
                   help="starting configuration: the paper's (default) or cuelearn's stronger one; "
                        "the flags below override it")
    p.add_argument("--shots", type=int, default=None,
                   help="shots to train for (default 5000; with --resume: a new total, default the run's own)")
    p.add_argument("--out", required=True, help="run folder, e.g. runs/NAME")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    for flag, field, kind, help_ in _CONFIG_FLAGS:
        if kind is None:
            p.add_argument(flag, dest=field, action="store_true", default=None, help=help_)
        elif isinstance(kind, tuple):
            p.add_argument(flag, dest=field, choices=kind, default=None, help=help_)
        else:
            p.add_argument(flag, dest=field, type=kind, default=None, help=help_)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the run's metadata as one JSON object")


def config_from_args(args):
    """The TrainConfig of a new run: the preset, then the flags given."""
    from ..experiments.train import TrainConfig

    given = {field: getattr(args, field) for _, field, _, _ in _CONFIG_FLAGS if getattr(args, field) is not None}
    if "expert_prefer_clear" in given:  # the switch says the opposite
        given["expert_prefer_clear"] = not given["expert_prefer_clear"]
    if args.shots is not None:
        given["shots"] = args.shots
    return TrainConfig.preset(args.preset, **given)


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
            cfg = config_from_args(args)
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

