"""A network player (a run folder or weights file from ``cuelearn train``) inside a player node.

Playing. The contract's balls messages are read through the env's own observation encoding
(``env.encodings.ObservationEncoding.encode_batch`` on the ball positions and potted flags),
so the network sees exactly what it saw in training. The shot played is drawn about the
network's output by ``agents.Exploration`` with the run's rank (or ``--rank``) and the
confidence it reached, as ``cuelearn evaluate`` plays a run.

Learning (``--learn``), as ``experiments.train`` does it, shot by shot: the mean shot from one
forward pass over the tables waiting, the played shot drawn about it, then for every reply
one ``agents.Reinforcement.learn`` step with the run's method (and replay settings) and the
confidence update. The online run is a run folder of its own (``out``) in train's layout:

* ``config.json``: the source run's training config (its ``config.json``, or the settings
  in its weights file), with ``num_envs`` = the number of tables played;
* ``model.safetensors``: the weights with train's player info (observation, action, table,
  max_speed, method, rank, arrive_speed, confidence, shots), loadable by ``load_weights``,
  ``evaluate`` and ``player-node``;
* ``checkpoint.safetensors``: weights, momentum buffers, replay buffer, and in its header the
  counters, the confidence and the generator states;
* ``metadata.json`` (progress; ``"online"`` says where it came from), ``shots.csv`` and
  ``games.csv`` in train's columns (``first_hit`` is empty: the contract does not carry it;
  ``table`` is the table id).

Every file is written atomically, every ``--checkpoint-every`` shots and when the node stops.
An online run is not resumable by ``train --resume`` (it has no env snapshot); point
``player-node --learn`` at it to continue learning into a new folder.
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .brains import Brain, Decision, balls_from_message
from .contract import ShotRequest

ONLINE_SUFFIX = "-online"
# experiments.train's log columns (nodes sit below experiments, so they are repeated here;
# tests/test_nodes.py checks they stay equal)
SHOT_FIELDS = ("shot", "table", "game", "game_shot", "power", "angle", "mean_power", "mean_angle", "reward",
               "first_hit", "hit_red", "reds_potted", "white_potted", "target", "loss", "confidence")
GAME_FIELDS = ("game", "table", "first_shot", "end_shot", "shots", "total", "reds_potted", "white_potted",
               "no_hit", "cleared")
# train's player info keys, all TrainConfig fields
PLAYER_INFO = ("observation", "action", "table", "max_speed", "method", "rank", "arrive_speed")


class NetworkBrain(Brain):
    """``agents.NetworkPlayer``'s network on the wire's balls messages; learns online when ``learn``."""

    name = "network"

    def __init__(self, learner, info: Mapping[str, Any], *, source: Path, run_config: Mapping[str, Any] | None = None,
                 table: str | None = None, rank: float | None = None, learn: bool = False, seed: int | None = None,
                 out: Path | None = None, tables: int = 1):
        from cuelearn.agents import Exploration
        from cuelearn.agents.reinforcement import reinforcement_for_run
        from cuelearn.env.encodings import ObservationEncoding
        from cuelearn.game import DEFAULT_MAX_SPEED
        from cuelearn.physics import get_table

        rc = dict(run_config or {})
        self.learner = learner
        self.info = dict(info)
        self.source = source
        self.learning = bool(learn)
        self.obs_name = str(self.info.get("observation", rc.get("observation", "tuples")))
        self.action_encoding = str(self.info.get("action", rc.get("action", "vector")))
        self.table_name = table or str(self.info.get("table", rc.get("table", "pool-7ft")))
        self.table = get_table(self.table_name)
        self.obs = ObservationEncoding(self.obs_name, self.table)
        n_obs = int(np.prod(self.obs.space.shape))
        if n_obs != learner.config.input_size:
            raise ValueError(f"{source}: the network has {learner.config.input_size} inputs but the "
                             f"{self.obs_name!r} observation has {n_obs} values")
        self.max_speed = float(self.info.get("max_speed", rc.get("max_speed", DEFAULT_MAX_SPEED)))
        self.method = str(self.info.get("method", rc.get("method", "positive")))
        self.rank = float(self.info.get("rank", rc.get("rank", 0.0)) if rank is None else rank)
        self.arrive_speed = float(self.info.get("arrive_speed", rc.get("arrive_speed", 1.0)))
        # the confidence the run reached: training goes on from it, playing uses its spread
        conf = float(self.info.get("confidence", 0.0 if learn else 1.0))
        defaults = Exploration()  # the training defaults, for runs that do not record their own
        self.exploration = Exploration(rank=self.rank, explore=1.0, confidence=min(1.0, max(0.0, conf)),
                                       step=float(rc.get("confidence_step", defaults.step)),
                                       target_success=float(rc.get("target_success", defaults.target_success)),
                                       max_speed=self.max_speed)
        self.expert_choice = str(self.info.get("expert_choice", rc.get("expert_choice", "first")))
        self.rng = np.random.default_rng(seed)
        self.run_config = rc
        self.reinforcement = None
        if self.learning:
            # the run's own learning, with what the weights record taking precedence
            run = {**rc, "method": self.method, "observation": self.obs_name, "action": self.action_encoding,
                   "max_speed": self.max_speed, "arrive_speed": self.arrive_speed, "expert_choice": self.expert_choice,
                   "expert_prefer_clear": bool(self.info.get("expert_prefer_clear", rc.get("expert_prefer_clear", True)))}
            self.reinforcement = reinforcement_for_run(
                learner, run, rng=np.random.default_rng(None if seed is None else [int(seed), 0xEE]))
        self.out = out
        self.tables = int(tables)
        self.shots = 0
        self.games = 0
        self.started = time.perf_counter()
        self._logs_open = False

    def describe(self) -> dict[str, Any]:
        return {"player": "network", "source": str(self.source), "observation": self.obs_name,
                "action": self.action_encoding, "table": self.table_name, "rank": self.rank,
                "confidence": round(self.exploration.confidence, 4), "learning": self.learning,
                "method": self.method if self.learning else None,
                "out": str(self.out) if self.out is not None else None}

    # ------------------------------------------------------------ playing
    def _observe(self, messages: Sequence[Mapping[str, Any]]) -> np.ndarray:
        from cuelearn.physics import POCKETED, STATIONARY

        pos = np.array([[(b["x"], b["y"]) for b in m["balls"]] for m in messages], dtype=np.float64)
        motion = np.array([[POCKETED if b["potted"] else STATIONARY for b in m["balls"]] for m in messages],
                          dtype=np.int64)
        return self.obs.encode_batch(pos, motion)

    def act(self, balls_messages):
        from cuelearn.agents import decode_actions, encode_shots

        obs = self._observe(balls_messages)
        means = self.learner.predict(obs)
        mp, ma = decode_actions(means, self.action_encoding)
        p, a = self.exploration.sample(mp, ma, self.rng)
        actions = encode_shots(p, a, self.action_encoding)
        # the shot sent is the one the action encodes (as the env decodes it)
        power, angle = decode_actions(actions, self.action_encoding)
        need_balls = self.learning and self.method != "positive"
        out = []
        for i in range(len(balls_messages)):
            balls = balls_from_message(balls_messages[i], self.table.width, self.table.length) if need_balls else None
            ctx = (obs[i], actions[i], balls, float(mp[i]), float(ma[i]))
            out.append(Decision(ShotRequest(float(power[i]), float(angle[i])), ctx))
        return out

    # ------------------------------------------------------------ learning
    def learn(self, decision: Decision, reply: Mapping[str, Any], game: Any = None) -> None:
        if not self.learning or decision.context is None:
            return
        obs, action, balls, mean_p, mean_a = decision.context
        reward = float(reply["reward"])
        upd = self.reinforcement.learn(obs, action, reward, balls)
        conf = self.exploration.update(reward > 0)
        if self.out is not None:
            self._open_logs()
            req = decision.request
            self._shot_w.writerow((
                self.shots, game.table if game is not None else "", game.game if game is not None else "",
                game.shots if game is not None else "", f"{req.power:.5f}", f"{req.angle:.5f}", f"{mean_p:.5f}",
                f"{mean_a:.5f}", f"{reward:g}", "", int(bool(reply["hit_red"])), len(reply["potted"]),
                int(bool(reply["white_potted"])), upd.source or "", "" if math.isnan(upd.loss) else f"{upd.loss:.6f}",
                f"{conf:.5f}"))
        self.shots += 1

    def game_over(self, game: Any, cleared: bool) -> None:
        if not self.learning:
            return
        self.games += 1
        if self.out is not None:
            self._open_logs()
            self._game_w.writerow((game.game, game.table, game.first_shot, game.first_shot + game.shots - 1,
                                   game.shots, f"{game.total:g}", game.reds_potted, game.white_potted,
                                   game.shots - game.hit_red, int(bool(cleared))))

    # ------------------------------------------------------------ files
    def _open_logs(self) -> None:
        if self._logs_open:
            return
        from cuelearn.agents.checkpoint import atomic_write_json

        self.out.mkdir(parents=True, exist_ok=True)
        config = dict(self.run_config)
        config.update({k: getattr(self, a) for k, a in (("observation", "obs_name"), ("action", "action_encoding"),
                                                          ("table", "table_name"), ("max_speed", "max_speed"),
                                                          ("method", "method"), ("rank", "rank"),
                                                          ("arrive_speed", "arrive_speed"))})
        config["num_envs"] = self.tables
        atomic_write_json(self.out / "config.json", config)
        self._shot_fh = open(self.out / "shots.csv", "w", newline="")
        self._game_fh = open(self.out / "games.csv", "w", newline="")
        self._shot_w = csv.writer(self._shot_fh)
        self._game_w = csv.writer(self._game_fh)
        self._shot_w.writerow(SHOT_FIELDS)
        self._game_w.writerow(GAME_FIELDS)
        self._logs_open = True

    def checkpoint(self, final: bool = False) -> str | None:
        if not self.learning or self.out is None:
            return None
        from cuelearn.agents.checkpoint import atomic_write_json, save_checkpoint, save_weights

        self._open_logs()
        for fh in (self._shot_fh, self._game_fh):
            fh.flush()
            os.fsync(fh.fileno())
        elapsed = time.perf_counter() - self.started
        r = self.reinforcement
        tensors = dict(self.learner.tensors())
        tensors.update(r.replay_arrays())
        state = {"shots": self.shots, "games": self.games, "elapsed": elapsed, "updates": self.learner.updates,
                 "confidence": self.exploration.confidence, "rng": self.rng.bit_generator.state,
                 "replay_rng": r.rng.bit_generator.state, "replay_count": r.replay_count,
                 "expert_calls": r.expert_calls, "online": {"from": str(self.source), "tables": self.tables}}
        save_checkpoint(self.out / "checkpoint.safetensors", tensors, state)
        info = {k: v for k, v in self.info.items() if k != "network"}
        info.update({"observation": self.obs_name, "action": self.action_encoding, "table": self.table_name,
                     "max_speed": self.max_speed, "method": self.method, "rank": self.rank,
                     "arrive_speed": self.arrive_speed})
        info["confidence"] = self.exploration.confidence
        info["shots"] = int(self.info.get("shots", 0)) + self.shots
        save_weights(self.out / "model.safetensors", self.learner, info)
        from cuelearn import __version__

        atomic_write_json(self.out / "metadata.json", {
            "cuelearn_version": __version__, "shots": self.shots, "games": self.games, "elapsed_s": round(elapsed, 3),
            "shots_per_s": round(self.shots / elapsed, 1) if elapsed > 0 else None, "updates": self.learner.updates,
            "expert_calls": r.expert_calls, "confidence": self.exploration.confidence, "finished": bool(final),
            "online": {"from": str(self.source), "tables": self.tables, "node": "player-node --learn"}})
        if final:
            self._shot_fh.close()
            self._game_fh.close()
            self._logs_open = False
        return str(self.out)


def load_network_brain(spec: str, *, table: str | None = None, rank=None, learn: bool = False, seed=None,
                       out=None, tables: int = 1, **options) -> NetworkBrain:
    """Load ``spec`` (a run folder or a weights file); ValueError (one sentence) if it is neither,
    or when ``learn`` would write into a folder that already holds a run."""
    from cuelearn.agents.checkpoint import load_weights, weights_path

    p = Path(spec)
    if not p.exists():
        raise ValueError(f"{spec} is neither `random`, `expert`, a run folder nor a weights file (it does not exist)")
    learner, info = load_weights(p)
    run_config: dict[str, Any] = {}
    cfg_file = (p if p.is_dir() else weights_path(p).parent) / "config.json"
    if cfg_file.is_file():
        try:
            loaded = json.loads(cfg_file.read_text())
            if isinstance(loaded, dict):
                run_config = loaded
        except (OSError, json.JSONDecodeError):
            pass  # a weights file beside an unrelated config.json: the weights' info is enough
    out_dir = None
    if learn:
        if out is not None:
            out_dir = Path(out)
        else:
            base = p if p.is_dir() else weights_path(p).parent
            out_dir = base.with_name(base.name + ONLINE_SUFFIX)
        if (out_dir / "checkpoint.safetensors").exists() or (out_dir / "model.safetensors").exists():
            raise ValueError(f"{out_dir} already holds a run; give --out another folder")
        if out_dir.resolve() == (p if p.is_dir() else weights_path(p).parent).resolve():
            raise ValueError("--out must not be the run being played (it would overwrite it)")
    return NetworkBrain(learner, info, source=p, run_config=run_config, table=table, rank=rank, learn=learn,
                        seed=seed, out=out_dir, tables=tables)
