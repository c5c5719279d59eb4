"""Training with its tables on actors: actors play the shots, one learner learns them.

The actors live wherever the run's executor puts them (``experiments.executor``:
local processes, or Ray actors on a cluster through ``cuelearn.scale``'s
``RayExecutor``, which is ``train --ray``).

The run's ``num_envs`` tables are dealt to ``actors`` actors in
contiguous slices (actor a: tables ``a*N//A .. (a+1)*N//A - 1``). Each actor
holds its tables exactly as the local trainer holds them (the vector env,
table i's layouts from ``layout_seed("train-layouts", seed, i)``), a copy
of the player (the same class and config, learning, so it plays as the
learner would) and its exploration generator: actor 0 the local trainer's
``default_rng([seed, 0x5EED])``, actor a > 0 ``default_rng([seed, 0x5EED, a])``.

One step (a *round*): every actor plays one shot on each of its tables
(``act``, ``env.step``, new games on the tables whose game ended) and sends
the transitions. The learner (this process) puts the actors' rows together
in table order and learns them with ``player.observe``, one shot at a time in
table order, exactly as the local trainer learns a step; it logs them to the
run folder as the local trainer does.

Weights: every ``sync`` = K steps the learner sends its weights and
confidence to the actors (``executor.share`` once, every actor reads it); the K
steps of a block are played with the weights of its start, the actors
running ahead while the learner learns the earlier steps of the block. K = 1
is the local rule (the B actions of a step chosen by weights at most B - 1
updates old; K adds up to (K - 1) * B). With one actor and K = 1 the run is
the local run, bit for bit (``tests/test_ray.py``, ``tests/test_executor.py``); with several actors it
differs from it only in the actors' own generators.

Checkpoints are the local trainer's, taken between blocks: the tables of all
actors merged into one env state of N tables, the generator of actor 0 as
``rng``, the others and (actors, sync) under ``ray`` (the key names the mode,
whatever executor ran it: run folders of earlier versions keep reading);
``metadata.json`` states ``ray`` too. A run ends (and stops, on Ctrl-C or ``stop_after``) at
the end of a block: the first whole block reaching ``shots``. A lost actor
stops the run with one sentence; ``--resume`` continues it exactly from its
last checkpoint, on any executor with at least ``actors`` CPUs.
"""

from __future__ import annotations

import json
import time

import numpy as np

from ..agents.interface import Transition
from .common import layout_seed, make_vector_env
from .executor import Executor, WorkerLost
from .train import Trainer, TrainConfig, _TableGames

__all__ = ["ActorTrainer", "TableActor", "table_slices", "merge_env_states", "split_env_state", "actor_rng",
           "ActorLost", "run_mode", "model_weights", "CALLS_PER_BLOCK"]


class ActorLost(RuntimeError):
    """An actor (its process or node) went away mid-run (one sentence)."""


def table_slices(num_envs: int, actors: int) -> list[list[int]]:
    """The tables of each actor: contiguous slices, in table order."""
    n, a = int(num_envs), int(actors)
    return [list(range(k * n // a, (k + 1) * n // a)) for k in range(a)]


def actor_rng(seed: int, actor: int) -> np.random.Generator:
    """Actor ``actor``'s exploration generator (actor 0: the local trainer's)."""
    return np.random.default_rng([int(seed), 0x5EED] if actor == 0 else [int(seed), 0x5EED, int(actor)])


def merge_env_states(parts: list[tuple[dict, dict]]) -> tuple[dict, dict]:
    """The env states of the actors' slices as one state of all the tables."""
    arrays = {k: np.concatenate([a[k] for a, _ in parts]) for k in parts[0][0]}
    info = {k: [x for _, inf in parts for x in inf[k]] for k in parts[0][1]}
    return arrays, info


def split_env_state(arrays: dict, info: dict, slices: list[list[int]]) -> list[tuple[dict, dict]]:
    out = []
    for rows in slices:
        lo, hi = rows[0], rows[-1] + 1
        out.append(({k: np.asarray(v)[lo:hi] for k, v in arrays.items()}, {k: list(v[lo:hi]) for k, v in info.items()}))
    return out


class TableActor:
    """A slice of the run's tables, a playing copy of the player and a generator (module docstring)."""

    def __init__(self, config: dict, tables: list[int], actor: int):
        from ..agents.network import NetworkPlayer

        c = TrainConfig.from_dict(config, complete=True)
        self.env = make_vector_env(len(tables), c.player.observation, c.player.action, c.player.table, c.max_shots,
                                   c.layout, c.player.max_speed)
        self.tables = self.env.unwrapped
        self.player = NetworkPlayer.create(c.player, seed=c.seed, name=f"actor {actor}")
        self.rng = actor_rng(c.seed, actor)
        self.obs, _ = self.env.reset(seed=[layout_seed("train-layouts", c.seed, i) for i in tables])

    def set_weights(self, weights: dict, confidence: float) -> None:
        self.player.learner.load_tensors(weights, source="the learner's weights")
        self.player.exploration.confidence = float(confidence)

    def step(self) -> dict:
        """One shot on each table, as ``Trainer._step`` plays it; what the learner needs."""
        t0 = time.perf_counter()
        obs, player = self.obs, self.player
        balls = self.tables.balls() if player.needs_balls else None
        actions = player.act(obs, balls, self.rng)
        next_obs, rewards, terms, truncs, info = self.env.step(actions.astype(np.float32))
        done = np.asarray(terms) | np.asarray(truncs)
        if done.any():
            next_obs, _ = self.env.reset(options={"reset_mask": done})
        self.obs = next_obs
        return {"obs": obs, "actions": actions, "rewards": rewards, "balls": balls, "terms": np.asarray(terms),
                "done": done, "white_potted": np.asarray(info["white_potted"]), "hit_red": np.asarray(info["hit_red"]),
                "first_hit": list(info["first_hit"]), "potted": list(info["potted"]),
                "last": dict(player.last), "seconds": time.perf_counter() - t0}

    def play(self, rounds: int) -> list[dict]:
        """``rounds`` steps in a row (one Ray call for several: the call's cost is paid once)."""
        return [self.step() for _ in range(int(rounds))]

    def get_state(self):
        arrays, info = self.tables.get_state()
        return arrays, info, self.rng.bit_generator.state

    def set_state(self, arrays: dict, info: dict, rng_state: dict) -> None:
        self.tables.set_state(arrays, info)
        self.rng.bit_generator.state = rng_state
        self.obs = self.tables.observations()

    def close(self) -> None:
        self.env.close()


CALLS_PER_BLOCK = 4  # calls a block of steps is asked for in, per actor


def model_weights(player) -> dict:
    """What playing needs of the learner: its parameters (not its optimiser's state)."""
    return {k: v for k, v in player.learner.tensors().items() if k.startswith("model.")}


def run_mode(folder) -> dict | None:
    """The ``ray`` entry (actors, sync) of a run folder's metadata, None for a local run."""
    from pathlib import Path

    p = Path(folder) / "metadata.json"
    try:
        meta = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    ray_meta = meta.get("ray") if isinstance(meta, dict) else None
    return ray_meta if isinstance(ray_meta, dict) else None


class ActorTrainer(Trainer):
    """``Trainer`` with its tables on the actors of an executor (module docstring).

    actors, sync: for a new run (default: one actor per CPU of the executor,
    at most ``num_envs``; K = 1). A resumed run keeps its own (a local run
    continues as one actor with K = 1); asking for others is a ValueError.
    """

    def __init__(self, config: TrainConfig, out, *, executor: Executor, resume: bool = False,
                 shots: int | None = None, actors: int | None = None, sync: int | None = None):
        self.executor = executor
        self._resuming = bool(resume)
        self._asked = (actors, sync)
        self._cpus = int(executor.cpus)
        self.actors: list = []
        self.step_seconds = 0.0   # actors' own time in step(), summed
        self.learn_seconds = 0.0  # the learner's time in observe()
        self.wait_seconds = 0.0   # the learner waiting for the actors' steps
        if not resume:  # (checked before the run folder is created)
            self.config = config
            self._mode()
        super().__init__(config, out, resume=resume, shots=shots)

    # ------------------------------------------------------------ building
    def _mode(self) -> tuple[int, int]:
        c = self.config
        want_a, want_k = self._asked
        if self._resuming:
            have = run_mode(self.folder.path) or {"actors": 1, "sync": 1}
            A, K = int(have["actors"]), int(have["sync"])
            for name, want, got in (("actors", want_a, A), ("sync", want_k, K)):
                if want is not None and int(want) != got:
                    raise ValueError(f"--ray-{name} {want} differs from the run's {got}; a resumed run keeps its "
                                     "configuration")
        else:
            A = int(want_a) if want_a is not None else min(self._cpus, c.num_envs)
            K = 1 if want_k is None else int(want_k)
        if not 1 <= A <= c.num_envs:
            raise ValueError(f"--ray-actors must be in 1..{c.num_envs} (the run's tables), got {A}")
        if K < 1:
            raise ValueError(f"--ray-sync must be at least 1, got {K}")
        if A > self._cpus:
            where = "the Ray cluster" if self.executor.where == "ray" else f"the {self.executor.where} executor"
            raise ValueError(f"the run needs {A} actors (one CPU each) but {where} has {self._cpus} CPUs")
        return A, K

    def _build(self) -> None:
        from ..agents.network import NetworkPlayer

        c = self.config
        self.n_actors, self.sync = self._mode()
        self.slices = table_slices(c.num_envs, self.n_actors)
        self.player = NetworkPlayer.create(c.player, seed=c.seed, name=str(self.folder.path))
        cfg = c.to_dict()
        self.actors = [self.executor.start(TableActor, cfg, rows, a) for a, rows in enumerate(self.slices)]
        self.env = self.tables = self.rng = self.obs = None
        self.games = _TableGames.fresh(c.num_envs)
        self.shots_done = 0
        self.games_done = 0
        self.elapsed = 0.0
        self._synced = False
        self._get([a.call("get_state") for a in self.actors])  # the actors are up (or fail here)

    def _get(self, pending):
        try:
            return self.executor.gather(pending)
        except WorkerLost:
            raise ActorLost(f"a training actor was lost (its worker or node went away); the run folder "
                            f"{self.folder.path} holds the last checkpoint: continue with --resume") from None

    # ------------------------------------------------------------ state
    def _tables_state(self):
        parts = self._get([a.call("get_state") for a in self.actors])
        arrays, info = merge_env_states([(p[0], p[1]) for p in parts])
        self._actor_rngs = [p[2] for p in parts]
        return arrays, info, parts[0][2]

    def _extra_state(self) -> dict:
        return {"ray": {"actors": self.n_actors, "sync": self.sync, "rngs": self._actor_rngs[1:]}}

    def _check_mode(self, state: dict) -> None:
        have = state.get("ray") or {"actors": 1, "sync": 1}
        if (int(have["actors"]), int(have["sync"])) != (self.n_actors, self.sync):
            raise ValueError(f"the checkpoint of {self.folder.path} was taken with {have['actors']} actors and "
                             f"sync {have['sync']}, its metadata says {self.n_actors} and {self.sync}")

    def _set_tables_state(self, arrays, info, rng_state, state) -> None:
        rngs = [rng_state] + list((state.get("ray") or {}).get("rngs", []))
        if len(rngs) != self.n_actors:
            raise ValueError(f"it holds {len(rngs)} actor generators for {self.n_actors} actors")
        parts = split_env_state(arrays, info, self.slices)
        self._get([a.call("set_state", arr, inf, r) for a, (arr, inf), r in zip(self.actors, parts, rngs)])
        self._synced = False

    def _close_tables(self) -> None:
        for a in self.actors:
            try:
                a.stop()
            except Exception:  # pragma: no cover - already gone
                pass
        self.actors = []

    def metadata(self, summary: dict | None = None) -> dict:
        meta = super().metadata(summary)
        meta["ray"] = {"actors": self.n_actors, "sync": self.sync, "tables": [len(s) for s in self.slices],
                       "actor_step_s": round(self.step_seconds, 3), "learn_s": round(self.learn_seconds, 3),
                       "wait_s": round(self.wait_seconds, 3),
                       "worker_pids": sorted(self.executor.worker_pids),
                       "worker_ids": sorted(self.executor.worker_ids),  # Ray's worker ids (none outside Ray)
                       "rule": f"weights and confidence sent to the actors every {self.sync} steps"}
        return meta

    # ------------------------------------------------------------ loop
    def _broadcast(self) -> None:
        w = self.executor.share(model_weights(self.player))
        conf = float(self.player.exploration.confidence)
        for a in self.actors:
            a.tell("set_weights", w, conf)  # (an actor runs its calls in order: before its next steps)
        self._synced = True

    def _step(self) -> None:
        """One block: ``sync`` steps of every actor, learned step by step in table order.

        The block's steps are asked for in ``calls_per_block`` calls of
        several steps each (a Ray call costs about a millisecond here, a step
        of a few tables less), so that the learner starts on the first steps
        while the actors play the next ones."""
        if not self._synced:
            self._broadcast()
        n = max(1, -(-self.sync // CALLS_PER_BLOCK))  # steps per call
        sizes = [min(n, self.sync - c) for c in range(0, self.sync, n)]
        refs = [[a.call("play", k) for k in sizes] for a in self.actors]
        for c in range(len(sizes)):
            t0 = time.perf_counter()
            got = self._get([refs[a][c] for a in range(self.n_actors)])
            self.wait_seconds += time.perf_counter() - t0
            for r in range(sizes[c]):
                t1 = time.perf_counter()
                self._learn([got[a][r] for a in range(self.n_actors)])
                self.learn_seconds += time.perf_counter() - t1
        self._synced = False

    def _learn(self, parts: list[dict]) -> None:
        cat = lambda k: np.concatenate([p[k] for p in parts])  # noqa: E731
        obs, actions, rewards = cat("obs"), cat("actions"), cat("rewards")
        balls = None if parts[0]["balls"] is None else [b for p in parts for b in p["balls"]]
        info = {"white_potted": cat("white_potted"), "hit_red": cat("hit_red"),
                "first_hit": [x for p in parts for x in p["first_hit"]],
                "potted": [x for p in parts for x in p["potted"]]}
        self.player.last = {k: np.concatenate([p["last"][k] for p in parts]) for k in parts[0]["last"]}
        self.step_seconds += sum(float(p["seconds"]) for p in parts)
        updates = self.player.observe(Transition(obs, actions, rewards, balls, white_potted=info["white_potted"]))
        self._log(rewards, info, updates, cat("terms"), cat("done"))
