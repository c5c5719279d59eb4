"""cuelearn.experiments: train, evaluate and reproduce the paper; reports and plots.

* ``train``: ``TrainConfig``, ``Trainer`` / ``train`` (online learning on the native vector env,
  checkpoints, ``--resume``).
* ``evaluate``: ``make_player``, ``evaluate_player`` (held-out layouts, 95% bootstrap CIs);
  ``evaluate_on(executor, ...)``: the same, its games in chunks on an executor.
* ``executor``: the one executor seam (``ProcessExecutor`` here, Ray's in ``cuelearn.scale``) that
  evaluate, match, ladder and training (``train_actors.ActorTrainer``) run their parallel work on.
* ``reproduce``: the paper's experiments -> ``report/REPORT.md``.
* ``report``, ``plots``: logs, Markdown and figures.
"""
