"""Training the taught network in a rule game (``cuelearn train --game nine-ball|eight-ball``).

The player is ``agents.network.RuleTaughtPlayer`` (network kind
``rule-candidates``), built from the training config's player section (the
``taught`` preset's scorer: hidden sizes, activation, learning rate, replay;
the exploration rank is the noise it plays with while it learns). It plays
practice racks from the break, alone at the table (``rules_env``: when the
rules pass the turn it comes back to the table as it was left, with ball in
hand after a foul), rack k racked from ``layout_seed("train-layouts", seed,
k)``, every shot's noise drawn from one generator seeded ``[seed, 0x5EED]``;
after each shot it learns (``RuleTaughtPlayer.learn_shot``: its own legal
pots, the teacher's choice for the rest).

The run folder: ``config.json`` (the training config, with ``game``),
``model.safetensors`` (the player's weights, its game in their info; written
every ``checkpoint_every`` shots and at the end, atomically) and
``metadata.json`` (shots, racks, racks won, legal pots and fouls per shot over
the run and over its last 500 shots, the targets learned, seconds). There is
no checkpoint to continue from: a rule-game run is trained again, not resumed.
"""

from __future__ import annotations

import copy
import os
import time
from dataclasses import replace

import numpy as np

from ..env.rules_env import own_side, pottable
from ..game.rules_frame import RULE_GAMES, RulesFrame
from ..runs.files import atomic_write_json
from ..runs.run_folder import RunFolder
from .common import layout_seed
from .train import TrainConfig

__all__ = ["train_rule_game", "RULE_NETWORK", "RACK_SHOTS"]

RULE_NETWORK = "rule-candidates"  # the network kind the rule games train
RACK_SHOTS = 100                  # shots of one practice rack, at most (TrainConfig.max_shots caps it lower)


def train_rule_game(config: TrainConfig, game: str, out: str | os.PathLike, *, progress: bool = False) -> dict:
    """Train the taught network in ``game`` into the run folder ``out`` (module
    docstring); returns the metadata. ValueError (one sentence): an unknown
    game, or a folder that already holds a run."""
    if game not in RULE_GAMES:
        raise ValueError(f"game must be one of {', '.join(RULE_GAMES)}, got {game!r:.60}")
    config = replace(config, player=replace(config.player, network=replace(config.player.network, kind=RULE_NETWORK)))
    folder = RunFolder(out)
    if folder.holds_run():  # (a rule-game run is not resumed: RunFolder's own message offers --resume)
        raise ValueError(f"{folder.path} already holds a run; choose another folder")
    folder.create({"game": game, **config.to_dict()})
    try:
        return _train(config, game, folder, progress)
    finally:
        folder.close()


def _train(config: TrainConfig, game: str, folder: RunFolder, progress: bool) -> dict:
    from ..agents.network import NetworkPlayer

    from tqdm import tqdm

    c = config
    player = NetworkPlayer.create(c.player, seed=c.seed, name=str(folder.path), game=game)
    frame = RulesFrame(game, c.player.table)
    rng = np.random.default_rng([c.seed, 0x5EED])
    rack_shots = min(RACK_SHOTS, c.max_shots)
    shots = racks = won = 0
    pots, fouls = [], []
    t0 = time.perf_counter()
    bar = tqdm(total=c.shots, unit="shot", disable=not progress, dynamic_ncols=True, desc=f"train {game}")
    next_save = c.checkpoint_every
    try:
        while shots < c.shots:
            frame.reset(layout_seed("train-layouts", c.seed, racks))
            while not frame.over and len(frame.shots) < rack_shots and shots < c.shots:
                before = copy.copy(frame)  # (play replaces balls and context; the teacher reads these)
                targets = pottable(frame)
                kw = player.rule_shot(frame, rng)
                shot = frame.play(**kw)
                made = not shot.ruling.fouls and not shot.push_out and any(b in targets for b in shot.potted)
                player.learn_shot(before, kw, made)
                pots.append(made)
                fouls.append(bool(shot.ruling.fouls))
                own_side(frame)
                shots += 1
                bar.update(1)
                if shots >= next_save:
                    player.save_weights(folder.weights_file)
                    next_save += c.checkpoint_every
            racks += 1
            won += frame.outcome == "shooter_wins"
    finally:
        bar.close()
    player.save_weights(folder.weights_file)
    seconds = time.perf_counter() - t0
    from .. import __version__

    meta = {"cuelearn_version": __version__, "game": game, "shots": shots, "racks": racks, "racks_won": int(won),
            "target_shots": c.shots, "elapsed_s": round(seconds, 3), "shots_per_s": round(shots / max(seconds, 1e-9), 1),
            "pot_rate": float(np.mean(pots)) if pots else None, "foul_rate": float(np.mean(fouls)) if fouls else None,
            "last_500_pot_rate": float(np.mean(pots[-500:])) if pots else None,
            "last_500_foul_rate": float(np.mean(fouls[-500:])) if fouls else None,
            "played_targets": player.played_targets, "teacher_targets": player.teacher_targets,
            "updates": player.learner.updates, "finished": shots >= c.shots, "interrupted": False}
    atomic_write_json(folder.metadata_file, meta)
    return meta
