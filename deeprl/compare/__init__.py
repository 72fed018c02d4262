"""``python -m deeprl.compare RUN_OR_SWEEP_DIR ...``: many runs -> one comparison, offline, from
the run directories deeprl writes (``config.yaml``, ``summary.json``, and ``tb/`` or ``csv/``).

Runs are grouped by their config minus the seed (and minus what does not change what is learnt:
``resume``, ``progress``, ``threads``, ``checkpoint.*``, ``eval.video*``, ``logger.*``); each group is labelled by
the keys whose values differ between groups. Then, written to ``--out`` (default: the first
directory given, under ``compare/``):

* ``curves.png`` (and the TensorBoard image ``compare/curves`` in ``--out``/tb): a scalar tag
  (``--tag``, default ``eval/episode_return``) per group on a common frame grid, IQM or mean over
  the finished seeds (``--stat``) with a 95% stratified-bootstrap band (rliable), each seed's curve
  faint behind it; a run that stopped on solving keeps its last value to the end of the grid;
* ``scores.md``, ``scores.csv``, ``scores.json``: per group the final evaluation's IQM, median,
  mean and optimality gap (below the env's ``solved_return``) with 95% stratified-bootstrap
  intervals (rliable), runs, seeds, failed runs, the runs solved (as their ``summary.json`` says:
  the final evaluation) and solved during training (a periodic evaluation), time-to-solve (median,
  worst: the first periodic evaluation that solved), frames to solve and wall-clock; and the
  probability that each group improves on each other group (rliable);
* ``profile.png``: rliable's performance profile of the final scores.

Groups on different envs (returns on different scales) get a warning line, one table per env, and
improvement probabilities only between groups of the same env.

Runs that are still going (their ``run.lock`` is held), that crashed (``summary.json`` says
``"crashed": true``) or that stopped without a ``summary.json`` (killed) are listed as such and left
out of the statistics, never dropped silently.

``rliable`` is the ``compare`` extra (``pip install -e ".[compare]"``). rliable pins ``arch<8``,
and arch 7 does not import beside pandas 3, so the extra pins ``pandas<3``.

One job per module: ``runs`` (reading and grouping the runs, their curves), ``stats`` (the
bootstrap statistics), ``plots`` (the figures), ``report`` (what is written) and ``command`` (the
command line and :func:`compare`). rliable, matplotlib and TensorBoard's reader are imported where
they are used: they are the ``compare`` extra's, and a command without them says so in one line.
"""

from deeprl.compare.command import compare, main
from deeprl.compare.plots import draw_curves
from deeprl.compare.runs import find_runs, group_runs, latest_sweep, read_curves

__all__ = ["compare", "draw_curves", "find_runs", "group_runs", "latest_sweep", "main", "read_curves"]
