"""Beyond one machine: evaluation, matches, ladders and training on a Ray cluster.

Optional (``pip install 'cuelearn[ray]'``); only ``cuelearn.cli`` imports it,
and only for ``--ray``, so nothing of Ray is loaded otherwise.

* ``cluster``: ``cluster(address, workers=, timeout=)`` joins a cluster
  (``host:port``, ``auto``) or starts a private ``local`` one; one sentence
  (``ClusterError``) when there is none.
* ``players``: players on the wire (spec + weights bytes), built in the task
  with ``agents.load_player``.
* ``evaluate``: ``evaluate_on_ray`` -- chunks of games as Ray tasks, merged in
  game order: the local result, bit for bit.
* ``match``: ``match_on_ray`` and ``RayExecutor`` (``run_ladder``'s executor)
  -- chunks of frames as Ray tasks.
* ``train``: ``RayTrainer`` -- actors play, one learner learns in table order,
  weights sent every ``sync`` steps.

See docs/scale.md.
"""
