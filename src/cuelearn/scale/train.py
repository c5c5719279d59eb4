"""Training on a Ray cluster: ``experiments.train_actors.ActorTrainer`` with
its actors on Ray (``RayExecutor``); the rules of the run are that module's."""

from __future__ import annotations

from ..experiments.train_actors import (ActorLost, ActorTrainer, TableActor, actor_rng, merge_env_states, run_mode,
                                        split_env_state, table_slices)
from ..experiments.train import TrainConfig
from .executor import RayExecutor

__all__ = ["RayTrainer", "ActorLost", "TableActor", "table_slices", "merge_env_states", "split_env_state",
           "actor_rng", "run_mode"]


class RayTrainer(ActorTrainer):
    """``ActorTrainer`` on a Ray cluster of ``cpus`` CPUs (``train --ray``)."""

    def __init__(self, config: TrainConfig, out, *, resume: bool = False, shots: int | None = None,
                 actors: int | None = None, sync: int | None = None, cpus: int = 1):
        super().__init__(config, out, executor=RayExecutor(cpus), resume=resume, shots=shots, actors=actors,
                         sync=sync)
