"""``python -m deeprl.train [key=value ...]``: compose the config -> validate -> train.

The overrides are composed with Hydra's compose API and validated once, so a bad key or value
fails with one line and exit status 2, before any run directory exists; a single run then trains
on that composition. Hydra's app runs only for what Hydra alone does, and composes again there:
a sweep (``-m``, each run composed by its launcher), Hydra's answering flags (``--cfg job``,
``--help``) and Hydra's own ``hydra.*`` keys other than ``hydra.run.dir``.

    python -m deeprl.train algo=dqn env=cartpole seed=1 algo.lr=5e-4
    python -m deeprl.train hydra.run.dir=runs/mine total_frames=20000
    python -m deeprl.train resume=runs/dqn-cartpole/2026-12-13_09-00-00-s0 total_frames=80000

Besides Hydra's flags, two of deeprl's own say what a resumed run's directory may do:
``--trust-run-code`` (build the networks its config names though deeprl does not ship them) and
``--load-unverified`` (load a checkpoint without file digests). They are flags, not keys, so that
the directory's own config can never grant them.

One job per module:

- ``command``: the command line: the flags checked, the one composition validated, and Hydra's app
  for what only Hydra does;
- ``resolve``: the run's config from the overrides: composed, a resumed run's merged in, validated;
- ``job``: one run: built, trained in its run directory, and ended any way but success in one line;
- ``sweeps``: a multirun: the points it is validated at, its launcher's plugin, its runs' exit statuses.
"""

from deeprl.train.command import main
from deeprl.train.job import default_run_dir, fail, run_training
from deeprl.train.resolve import resolve_config, resume_config

__all__ = ["default_run_dir", "fail", "main", "resolve_config", "resume_config", "run_training"]
