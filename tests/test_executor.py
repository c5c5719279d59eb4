"""The one executor seam (``experiments.executor``) with local processes: evaluate, match and
training through it give the in-process results bit for bit, and the work ran in the workers.

(The Ray implementation is tested the same way against a loopback cluster in tests/test_ray.py.)
"""

from __future__ import annotations

import json
import os

import numpy as np

from cuelearn.agents import load_player
from cuelearn.experiments.evaluate import GAME_FIELDS, evaluate_on, evaluate_player
from cuelearn.experiments.executor import ProcessExecutor, default_chunk
from cuelearn.experiments.match import match_on, play_match
from cuelearn.experiments.train import TrainConfig, Trainer
from cuelearn.experiments.train_actors import ActorTrainer


def _assert_ran_in_workers(executor) -> None:
    """Every result came back stamped by a process other than this one (a driver computing the chunks
    itself would stamp its own pid)."""
    pids = executor.worker_pids
    assert pids, "no result was stamped with the process it ran in"
    assert os.getpid() not in pids, f"the work ran in the driver's process {os.getpid()}"
    assert len(pids) <= executor.cpus


def test_default_chunk():
    assert default_chunk(100, 2, 16) == 25  # 4 tasks: two per CPU
    assert default_chunk(1000, 2, 16) == 32  # two batches of tables
    assert default_chunk(1, 8, 16) == 1


def test_evaluate_through_local_processes_equals_in_process():
    specs = ["random", "expert:rank=1"]
    kw = dict(games=7, seed=3, layouts="random", max_shots=25, num_envs=2)
    here = [evaluate_player(load_player(s), **kw) for s in specs]
    ex = ProcessExecutor(2)
    there = evaluate_on(ex, [load_player(s) for s in specs], specs, chunk=3, **kw)  # 3 chunks a player
    for a, b in zip(here, there):
        assert a.metrics == b.metrics and a.shots == b.shots and a.settings == b.settings
        for k in GAME_FIELDS:
            assert np.array_equal(a.games[k], b.games[k]), k
    assert ex.report()["chunks"] == 6
    _assert_ran_in_workers(ex)


def test_match_through_local_processes_equals_in_process():
    here = play_match(load_player("expert:rank=1"), load_player("random"), frames=5, seed=2, tables=2, max_shots=30,
                      name_a="expert:rank=1", name_b="random")
    ex = ProcessExecutor(2)
    there = match_on(ex, "expert:rank=1", "random", 5, 2, tables=2, max_shots=30, chunk=2)
    a, b = here.to_json(), there.to_json()
    for x in (a, b):
        x.pop("seconds"), x.pop("frames_per_s")
    assert a == b and len(b["records"]) == 5
    _assert_ran_in_workers(ex)


def _same_run(a, b) -> None:
    from cuelearn.runs.checkpoint import read_safetensors

    for name in ("shots.csv", "games.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    (ta, ma), (tb, mb) = read_safetensors(a / "model.safetensors"), read_safetensors(b / "model.safetensors")
    assert set(ta) == set(tb) and all(np.array_equal(ta[k], tb[k]) for k in ta) and ma == mb


def test_training_on_a_local_process_actor_equals_the_local_run(tmp_path):
    """Training's parallel work (its tables, on actors) through the seam: one actor in a local process,
    weights after every step, is the in-process run bit for bit; the steps ran in the actor's process."""
    c = TrainConfig.preset("paper", method="negative", shots=48, seed=5, num_envs=4, checkpoint_every=24)
    Trainer(c, tmp_path / "here").run(progress=False)
    ex = ProcessExecutor(1)
    meta = ActorTrainer(c, tmp_path / "there", executor=ex, actors=1, sync=1).run(progress=False)
    _same_run(tmp_path / "here", tmp_path / "there")
    assert meta["ray"]["actors"] == 1
    _assert_ran_in_workers(ex)
    assert json.loads((tmp_path / "there" / "metadata.json").read_text())["ray"]["worker_pids"] == \
        sorted(ex.worker_pids)
