"""Beyond one machine: evaluation, matches, ladders and training on a Ray cluster.

Optional (``pip install 'cuelearn[ray]'``); only ``cuelearn.cli`` imports it,
and only for ``--ray``, so nothing of Ray is loaded otherwise.

* ``cluster``: ``cluster(address, workers=, timeout=)`` joins a cluster
  (``host:port``, ``auto``) or starts a private ``local`` one; one sentence
  (``ClusterError``) when there is none.
* ``executor``: ``RayExecutor``, the Ray implementation of the one executor
  seam (``experiments.executor``): Ray tasks for ``evaluate_on``,
  ``match_on`` and the ladder's chunks, Ray actors for training; players
  travel as specs (+ weights bytes, ``experiments.executor.wire_player``).
* ``train``: ``RayTrainer`` -- ``experiments.train_actors.ActorTrainer`` on
  Ray actors: actors play, one learner learns in table order, weights sent
  every ``sync`` steps.

See docs/scale.md.
"""
