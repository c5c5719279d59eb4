"""Training: the paper's network learning online on the native vector env.

One step plays one shot on each of ``num_envs`` tables (one
``simulate_batch`` call). The order of work in a step:

1. the network reads the B observations in one forward pass (the weights as
   they are after every earlier shot); the shots played are drawn about its
   outputs with the spread of the confidence at the start of the step;
2. the env plays the B shots;
3. the B transitions are learned **one at a time, in table order**: each is
   one back-propagation step on one sample (when its method makes a target),
   followed by the confidence update, exactly as if the B shots had been
   played one after another on one table.

So "shot by shot" here is sequential per transition, not per batch: every
shot gets its own update with the paper's learning rate and momentum, and
the only difference from one table is that the B actions of a step were
chosen by weights at most B - 1 updates older (16 updates out of thousands at
the default B = 16). Averaging the B gradients into one step would instead
divide the number of updates by B and change what the paper's learning rate
and momentum mean.

Tables whose game ended are reset at once (not at the env's next step), so
every step is a real shot on every table; the run's length is rounded up to
a whole number of steps.

Files in the run folder (``out``):

* ``config.json`` (the ``TrainConfig``), ``metadata.json`` (progress and the
  run's summary, rewritten at each checkpoint);
* ``model.safetensors`` (the network, loadable by ``load_weights``),
  ``checkpoint.safetensors`` (weights, momentum buffers, replay buffer, the
  tables' ball states, and in its header every generator state and counter);
* ``shots.csv`` (one row per shot), ``games.csv`` (one row per finished game);
* ``learning_curve.png``, ``fig4_games.png`` (plots, at the end).

Checkpoints every ``checkpoint_every`` shots (atomic writes): a kill loses at
most the shots since the last one; Ctrl-C or SIGTERM stops at the end of the
current step and checkpoints first. ``resume=True`` truncates the logs to the
checkpoint and continues: the tables, the network, the optimiser and every
generator are restored, so the resumed run plays and learns the same shots
as a run that was never stopped.
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..agents.checkpoint import (atomic_write_json, load_checkpoint, save_checkpoint, save_weights)
from ..agents.exploration import Exploration
from ..agents.reinforcement import METHODS, reinforcement_for_run
from .common import TRAIN_SEED_LIMIT, balls_of_tables, done_reset, make_vector_env, observe_tables, restore_tables, \
    snapshot_tables

__all__ = ["TrainConfig", "Trainer", "train", "SHOT_FIELDS", "GAME_FIELDS", "run_summary", "PRESETS"]

SHOT_FIELDS = ("shot", "table", "game", "game_shot", "power", "angle", "mean_power", "mean_angle", "reward",
               "first_hit", "hit_red", "reds_potted", "white_potted", "target", "loss", "confidence")
GAME_FIELDS = ("game", "table", "first_shot", "end_shot", "shots", "total", "reds_potted", "white_potted",
               "no_hit", "cleared")

OBS_CHOICES = ("tuples", "positions", "gray", "bgr")
ACTION_CHOICES = ("vector", "angle")


@dataclass
class TrainConfig:
    """A training run (``TrainConfig.preset`` builds one from ``PRESETS``). Defaults: the paper's best configuration (tuples in,
    vector out, 150-100-20 sigmoid network), positive reinforcement, games
    from seeded random layouts (``layout="rack"`` for the paper's racked
    start; evaluation is on held-out random layouts, see ``common``)."""

    method: str = "positive"
    shots: int = 5000
    seed: int = 0
    num_envs: int = 16
    observation: str = "tuples"
    action: str = "vector"
    table: str = "pool-7ft"
    layout: str = "random"
    max_shots: int = 300
    max_speed: float = 6.0
    hidden: tuple[int, ...] = (150, 100, 20)
    learning_rate: float = 0.2
    momentum: float = 0.6
    init: str = "glorot"
    center_inputs: bool = True
    activation: str = "sigmoid"
    rank: float = 0.0
    confidence_step: float = 0.01
    target_success: float = 0.2
    arrive_speed: float = 1.0
    expert_choice: str = "first"
    expert_prefer_clear: bool = True
    replay_size: int = 0
    replay_steps: int = 1
    replay_targets: str = "positive"
    replay_batch: int = 1
    symmetry: bool = False
    checkpoint_every: int = 500
    torch_threads: int = 1

    def __post_init__(self) -> None:
        self.hidden = tuple(int(h) for h in self.hidden)
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; choose one of {', '.join(METHODS)}")
        if self.observation not in OBS_CHOICES:
            raise ValueError(f"unknown observation {self.observation!r}; choose one of {', '.join(OBS_CHOICES)}")
        if self.action not in ACTION_CHOICES:
            raise ValueError(f"unknown action {self.action!r}; choose one of {', '.join(ACTION_CHOICES)}")
        if self.layout not in ("rack", "random"):
            raise ValueError(f"training layout must be 'rack' or 'random', got {self.layout!r}")
        if int(self.shots) < 1:
            raise ValueError(f"shots must be >= 1, got {self.shots}")
        if not 0 <= int(self.seed) < TRAIN_SEED_LIMIT:
            raise ValueError(f"training seed must be in [0, {TRAIN_SEED_LIMIT}), got {self.seed}")
        if not 1 <= int(self.num_envs) <= 1024:
            raise ValueError(f"num_envs must be in 1..1024, got {self.num_envs}")
        if int(self.checkpoint_every) < 1:
            raise ValueError(f"checkpoint_every must be >= 1 shot, got {self.checkpoint_every}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def preset(cls, name: str = "paper", **overrides) -> "TrainConfig":
        """The configuration ``PRESETS[name]``, with ``overrides`` on top."""
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
        return cls.from_dict({**PRESETS[name], **overrides})

    @classmethod
    def from_dict(cls, d: dict) -> "TrainConfig":
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown training config keys: {', '.join(sorted(unknown))}")
        return cls(**d)

    def network_config(self, input_size: int, output_size: int):
        from ..agents.network import NetworkConfig

        return NetworkConfig(input_size=input_size, hidden=self.hidden, output_size=output_size,
                             learning_rate=self.learning_rate, momentum=self.momentum, seed=self.seed,
                             init=self.init, center_inputs=self.center_inputs, activation=self.activation)

    def player_info(self) -> dict:
        """What a weights file needs besides the network to play as trained."""
        return {"observation": self.observation, "action": self.action, "table": self.table,
                "max_speed": self.max_speed, "method": self.method, "rank": self.rank,
                "confidence_step": self.confidence_step, "target_success": self.target_success,
                "arrive_speed": self.arrive_speed, "expert_choice": self.expert_choice,
                "expert_prefer_clear": self.expert_prefer_clear}


# Named configurations. "paper": the paper's best configuration as it
# describes it (the TrainConfig defaults; the method is chosen per run).
# "cuelearn": the paper's negative-neutral scheme with what made it learn to
# aim within a CI-sized run (docs/players.md, "A player that beats the random
# player"): tanh hidden layers, replay of the expert's targets in minibatches, the
# table's mirror images, an expert that keeps to the first red on the table
# and arrives softly (0.5 m/s), and a confidence that follows success five
# times faster (so a frozen player that keeps failing widens its spread
# within a few shots instead of a few dozen).
PRESETS: dict[str, dict] = {
    "paper": {},
    "cuelearn": dict(method="negative-neutral", activation="tanh", learning_rate=0.02, replay_size=20000,
                     replay_targets="expert", replay_batch=32, symmetry=True, expert_prefer_clear=False,
                     arrive_speed=0.5, confidence_step=0.05),
}


def run_summary(shots: list[dict] | None = None, games: list[dict] | None = None, num_envs: int = 1) -> dict:
    """Summary of a run from its logs: accumulated rates over all shots and the
    rates of the last game(s). "Last game" is, with N tables, the N games that
    finished last (pooled); with one table the paper's last game."""
    out: dict = {}
    if shots:
        r = np.array([float(s["reward"]) for s in shots])
        wp = np.array([int(s["white_potted"]) for s in shots])
        hit = np.array([int(s["hit_red"]) for s in shots])
        pot = np.array([int(s["reds_potted"]) for s in shots])
        out.update(shots=len(r), mean_reward=float(r.mean()), white_potted_rate=float(wp.mean()),
                   hit_rate=float(hit.mean()), no_hit_rate=float(1 - hit.mean()),
                   reds_potted_per_shot=float(pot.mean()))
    if games:
        n = max(1, int(num_envs))
        last = sorted(games, key=lambda g: int(g["end_shot"]))[-n:]
        ls = sum(int(g["shots"]) for g in last)
        out.update(games=len(games), last_games=len(last),
                   last_game_white_potted_rate=float(sum(int(g["white_potted"]) for g in last) / max(1, ls)),
                   mean_shots_per_game=float(np.mean([int(g["shots"]) for g in games])),
                   games_cleared=int(sum(int(g["cleared"]) for g in games)))
    return out


class _StopFlag:
    """SIGINT / SIGTERM set a flag the loop reads at the end of a step; a
    second signal interrupts at once."""

    def __init__(self) -> None:
        self.stop = False
        self._old: dict = {}

    def __enter__(self):
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.getsignal(sig)
                signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.stop:
            raise KeyboardInterrupt
        self.stop = True

    def __exit__(self, *exc):
        for sig, h in self._old.items():
            signal.signal(sig, h)
        return False


@dataclass
class _TableGames:
    """Per-table bookkeeping of the game in progress."""

    game: np.ndarray
    first_shot: np.ndarray
    shots: np.ndarray
    total: np.ndarray
    reds: np.ndarray
    white: np.ndarray
    no_hit: np.ndarray
    next_game: int

    @classmethod
    def fresh(cls, n: int) -> "_TableGames":
        z = lambda dt: np.zeros(n, dtype=dt)  # noqa: E731
        return cls(np.arange(n, dtype=np.int64), z(np.int64), z(np.int64), z(np.float64), z(np.int64),
                   z(np.int64), z(np.int64), n)

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> "_TableGames":
        return cls(np.array(d["game"], dtype=np.int64), np.array(d["first_shot"], dtype=np.int64),
                   np.array(d["shots"], dtype=np.int64), np.array(d["total"], dtype=np.float64),
                   np.array(d["reds"], dtype=np.int64), np.array(d["white"], dtype=np.int64),
                   np.array(d["no_hit"], dtype=np.int64), int(d["next_game"]))


class Trainer:
    """One training run in a folder (see the module docstring)."""

    def __init__(self, config: TrainConfig, out: str | os.PathLike, *, resume: bool = False,
                 shots: int | None = None):
        self.out = Path(out)
        self.resume = resume
        ckpt = self.out / "checkpoint.safetensors"
        if resume:
            if not ckpt.exists():
                raise FileNotFoundError(f"no checkpoint to resume in {self.out}")
            try:
                saved = json.loads((self.out / "config.json").read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise ValueError(f"run folder {self.out} has no readable config.json ({exc})") from None
            config = TrainConfig.from_dict(saved)
            if shots is not None:
                config.shots = int(shots)
        elif ckpt.exists():
            raise FileExistsError(f"{self.out} already holds a training run; use resume or another folder")
        self.config = config
        self._build()

    # ----------------------------------------------------------------- set-up
    def _build(self) -> None:
        import torch

        from ..agents.actions import action_size
        from ..agents.network import Learner

        c = self.config
        torch.set_num_threads(max(1, int(c.torch_threads)))
        self.env = make_vector_env(c.num_envs, c.observation, c.action, c.table, c.max_shots, c.layout, c.max_speed)
        obs_space = self.env.single_observation_space
        n_in = int(np.prod(obs_space.shape))
        self.learner = Learner(c.network_config(n_in, action_size(c.action)))
        self.exploration = Exploration(rank=c.rank, explore=1.0, confidence=0.0, step=c.confidence_step,
                                       target_success=c.target_success, max_speed=c.max_speed)
        self.rng = np.random.default_rng([c.seed, 0x5EED])
        self.reinforcement = reinforcement_for_run(self.learner, c.to_dict(), rng=np.random.default_rng([c.seed, 0xEE]))
        self.obs, _ = self.env.reset(seed=int(c.seed))
        self.tg = _TableGames.fresh(c.num_envs)
        self.shots_done = 0
        self.games_done = 0
        self.elapsed = 0.0
        self.resumed = 0
        self.interrupted = False
        self._offsets = {"shots.csv": 0, "games.csv": 0}
        self._recent: list[tuple[float, int]] = []
        if self.resume:
            self._load()
        else:
            self.out.mkdir(parents=True, exist_ok=True)
            atomic_write_json(self.out / "config.json", c.to_dict())

    def _load(self) -> None:
        import torch

        arrays, state = load_checkpoint(self.out / "checkpoint.safetensors")
        tensors = {k: torch.from_numpy(np.array(v)) for k, v in arrays.items() if k.startswith(("model.", "momentum."))}
        self.learner.load_tensors(tensors, source=f"checkpoint {self.out}")
        self.learner.updates = int(state["updates"])
        self.exploration.confidence = float(state["confidence"])
        self.rng.bit_generator.state = state["rng"]
        self.reinforcement.rng.bit_generator.state = state["replay_rng"]
        self.reinforcement.expert_calls = int(state["expert_calls"])
        self.reinforcement.load_replay(arrays, int(state["replay_count"]))
        restore_tables(self.env, arrays, state["tables"])
        self.obs = observe_tables(self.env)
        self.tg = _TableGames.from_dict(state["table_games"])
        self.shots_done = int(state["shots"])
        self.games_done = int(state["games"])
        self.elapsed = float(state["elapsed"])
        self.resumed = int(state.get("resumed", 0)) + 1
        self._offsets = dict(state["offsets"])
        for name, off in self._offsets.items():
            p = self.out / name
            if p.exists():
                with open(p, "r+b") as fh:
                    fh.truncate(int(off))

    # ------------------------------------------------------------ checkpoint
    def checkpoint(self) -> None:
        """Write the checkpoint, the weights and the metadata (atomically)."""
        for fh in (self._shot_fh, self._game_fh):
            fh.flush()
            os.fsync(fh.fileno())
        self._offsets = {"shots.csv": self._shot_fh.tell(), "games.csv": self._game_fh.tell()}
        env_arrays, tables = snapshot_tables(self.env)
        tensors = dict(self.learner.tensors())
        tensors.update(env_arrays)
        tensors.update(self.reinforcement.replay_arrays())
        state = {
            "shots": self.shots_done, "games": self.games_done, "elapsed": self.elapsed, "resumed": self.resumed,
            "updates": self.learner.updates, "confidence": self.exploration.confidence,
            "rng": self.rng.bit_generator.state, "replay_rng": self.reinforcement.rng.bit_generator.state,
            "replay_count": self.reinforcement.replay_count, "expert_calls": self.reinforcement.expert_calls,
            "tables": tables, "table_games": self.tg.to_dict(), "offsets": self._offsets,
        }
        save_checkpoint(self.out / "checkpoint.safetensors", tensors, state)
        info = self.config.player_info()
        info["confidence"] = self.exploration.confidence
        info["shots"] = self.shots_done
        save_weights(self.out / "model.safetensors", self.learner, info)
        atomic_write_json(self.out / "metadata.json", self.metadata())

    def metadata(self, summary: dict | None = None) -> dict:
        from .. import __version__

        return {
            "cuelearn_version": __version__, "shots": self.shots_done, "games": self.games_done,
            "target_shots": self.config.shots, "elapsed_s": round(self.elapsed, 3),
            "shots_per_s": round(self.shots_done / self.elapsed, 1) if self.elapsed > 0 else None,
            "updates": self.learner.updates, "expert_calls": self.reinforcement.expert_calls,
            "confidence": self.exploration.confidence, "resumed": self.resumed,
            "interrupted": self.interrupted, "finished": self.shots_done >= self.config.shots,
            "summary": summary,
        }

    # ------------------------------------------------------------------ loop
    def _open_logs(self) -> None:
        new_s = not (self.out / "shots.csv").exists() or self._offsets["shots.csv"] == 0
        new_g = not (self.out / "games.csv").exists() or self._offsets["games.csv"] == 0
        self._shot_fh = open(self.out / "shots.csv", "a" if not new_s else "w", newline="")
        self._game_fh = open(self.out / "games.csv", "a" if not new_g else "w", newline="")
        self._shot_w = csv.writer(self._shot_fh)
        self._game_w = csv.writer(self._game_fh)
        if new_s:
            self._shot_w.writerow(SHOT_FIELDS)
        if new_g:
            self._game_w.writerow(GAME_FIELDS)

    def _step(self) -> None:
        c = self.config
        B = c.num_envs
        obs = self.obs
        balls = balls_of_tables(self.env) if c.method != "positive" else [None] * B
        means = self.learner.predict(obs)
        from ..agents.actions import decode_actions, encode_shots

        mp, ma = decode_actions(means, c.action)
        p, a = self.exploration.sample(mp, ma, self.rng)
        actions = encode_shots(p, a, c.action)
        next_obs, rewards, terms, truncs, info = self.env.step(actions.astype(np.float32))
        first_hit = info.get("first_hit")
        hit_red = info.get("hit_red")
        potted = info.get("potted")
        white = info.get("white_potted")
        tg = self.tg
        for i in range(B):
            r = float(rewards[i])
            upd = self.reinforcement.learn(obs[i], actions[i], r, balls[i])
            conf = self.exploration.update(r > 0)
            n_pot = len(potted[i]) if potted is not None and potted[i] is not None else 0
            wp = bool(white[i]) if white is not None else False
            hr = bool(hit_red[i]) if hit_red is not None else False
            tg.shots[i] += 1
            tg.total[i] += r
            tg.reds[i] += n_pot
            tg.white[i] += int(wp)
            tg.no_hit[i] += int(not hr)
            self._shot_w.writerow((
                self.shots_done, i, int(tg.game[i]), int(tg.shots[i]), f"{p[i]:.5f}", f"{a[i]:.5f}",
                f"{mp[i]:.5f}", f"{ma[i]:.5f}", f"{r:g}", first_hit[i] if first_hit is not None and first_hit[i] else "",
                int(hr), n_pot, int(wp), upd.source or "", "" if math.isnan(upd.loss) else f"{upd.loss:.6f}",
                f"{conf:.5f}"))
            self._recent.append((r, int(wp)))
            self.shots_done += 1
        done = np.asarray(terms) | np.asarray(truncs)
        if done.any():
            for i in np.flatnonzero(done):
                cleared = bool(terms[i])
                self._game_w.writerow((int(tg.game[i]), int(i), int(tg.first_shot[i]), self.shots_done - B + int(i),
                                       int(tg.shots[i]), f"{tg.total[i]:g}", int(tg.reds[i]), int(tg.white[i]),
                                       int(tg.no_hit[i]), int(cleared)))
                self.games_done += 1
                tg.game[i] = tg.next_game
                tg.next_game += 1
                tg.first_shot[i] = self.shots_done
                tg.shots[i] = tg.total[i] = tg.reds[i] = tg.white[i] = tg.no_hit[i] = 0
            next_obs = done_reset(self.env, done)
        self.obs = next_obs
        if len(self._recent) > 2000:
            del self._recent[:-500]

    def run(self, progress: bool = True, stop_after: int | None = None) -> dict:
        """Train to ``config.shots`` (or stop after ``stop_after`` more shots);
        returns the metadata with the run's summary."""
        from tqdm import tqdm

        c = self.config
        self._open_logs()
        bar = tqdm(total=c.shots, initial=min(self.shots_done, c.shots), unit="shot", disable=not progress,
                   dynamic_ncols=True, desc=f"train {c.method}", smoothing=0.1)
        next_ckpt = (self.shots_done // c.checkpoint_every + 1) * c.checkpoint_every
        start_shots = self.shots_done
        t_last = time.perf_counter()
        try:
            with _StopFlag() as flag:
                while self.shots_done < c.shots:
                    before = self.shots_done
                    self._step()
                    now = time.perf_counter()
                    self.elapsed += now - t_last
                    t_last = now
                    bar.update(min(self.shots_done, c.shots) - min(before, c.shots))
                    if progress and self.shots_done % (4 * c.num_envs) < c.num_envs:
                        rec = self._recent[-500:]
                        bar.set_postfix(reward=f"{np.mean([x[0] for x in rec]):+.2f}",
                                        white=f"{np.mean([x[1] for x in rec]):.1%}",
                                        conf=f"{self.exploration.confidence:.2f}", refresh=False)
                    if self.shots_done >= next_ckpt:
                        self.checkpoint()
                        next_ckpt = (self.shots_done // c.checkpoint_every + 1) * c.checkpoint_every
                    if flag.stop or (stop_after is not None and self.shots_done - start_shots >= stop_after):
                        self.interrupted = flag.stop
                        break
                self.checkpoint()
        finally:
            bar.close()
            self._shot_fh.close()
            self._game_fh.close()
        summary = self.summary()
        meta = self.metadata(summary)
        atomic_write_json(self.out / "metadata.json", meta)
        if self.shots_done >= c.shots:
            try:
                from .plots import plot_run

                plot_run(self.out)
            except ImportError:  # pragma: no cover - matplotlib is a dependency
                pass
        self.env.close()
        return meta

    def summary(self) -> dict:
        from .report import read_csv

        return run_summary(read_csv(self.out / "shots.csv"), read_csv(self.out / "games.csv"), self.config.num_envs)


def train(config: TrainConfig, out, *, resume: bool = False, progress: bool = True, shots: int | None = None) -> dict:
    """Run (or resume) a training run; returns its metadata."""
    return Trainer(config, out, resume=resume, shots=shots).run(progress=progress)
