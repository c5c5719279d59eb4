"""cuelearn.experiments: train, evaluate and reproduce the paper; reports and plots.

* ``train``: ``TrainConfig``, ``Trainer`` / ``train`` (online learning on the native vector env,
  checkpoints, ``--resume``).
* ``evaluate``: ``make_player``, ``evaluate_player`` (held-out layouts, 95% bootstrap CIs).
* ``reproduce``: the paper's experiments -> ``report/REPORT.md``.
* ``report``, ``plots``: logs, Markdown and figures.
"""
