"""A run's bookkeeping: everything a training run does that is not an algorithm's and not a loop's,
one job per module. The spine the loops stand on; it imports no algorithm and no loop.

- ``directory``: the run directory (:class:`~deeprl.run.directory.Run`): config, log, logger,
  figures, checkpoints and ``summary.json``, and the ways a run stops;
- ``lock``: one process writes a run directory at a time;
- ``checkpoints``: checkpoints that never load damaged (sizes and digests), and which one to resume;
- ``replay_storage``, ``replay_priorities``: a replay buffer's checkpointed storage, and its
  prioritized sampler;
- ``session``: a training session's frames, progress line, episodes, divergence and batch ends;
- ``evaluator``: greedy evaluation during and after training (the ``deeprl.evaluate`` command
  evaluates a finished run with it);
- ``signals``: SIGINT and SIGTERM outside the loop's batches.

Seeding (``deeprl/seeding.py``) stays beside this package, below it: the envs seed with it too.

This package's ``__init__`` imports nothing, so that ``deeprl.run.signals`` and
``deeprl.run.lock`` come without torch."""
