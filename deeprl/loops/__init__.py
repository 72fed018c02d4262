"""The deep agents' training loops, written once per family (``deeprl/algos/contract.py`` says what
each calls): ``off_policy`` (collector -> replay buffer -> updates on samples) and ``on_policy``
(collector -> advantages -> epochs of minibatch updates). :func:`train` picks the loop of an
algorithm's family; a tabular method runs its own ``learn`` on the same bookkeeping."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterable, Mapping

import torch
from torchrl.collectors import Collector

from deeprl.config import policy_acceleration, resolve_device
from deeprl.loops.preallocated import PreallocatedCollector
from deeprl.run.directory import WorkerDied
from deeprl.seeding import seed_everything

FAMILIES = {"off_policy": "deeprl.loops.off_policy", "on_policy": "deeprl.loops.on_policy"}


def train(agent, run, env, eval_env, scorer=None) -> dict:
    """Train ``agent`` (built on ``env``) in ``run`` with its family's loop; returns the summary.
    ``scorer``: what scores each evaluation's greedy policy beside its return (on a course MDP, the
    caller's :func:`deeprl.tabular.runs.course_scorer`), or None."""
    return importlib.import_module(FAMILIES[agent.family]).train(agent, run, env, eval_env, scorer)


def new_state() -> dict:
    """A deep run's counters, checkpointed as JSON (restored in place on resume)."""
    return {"frames": 0, "updates": 0, "episodes": 0, "wall_seconds": 0.0}


def compiled_update(agent, cfg):
    """``agent.update``, through ``torch.compile`` with ``compile=true`` (it is a function of the
    batch and the agent's modules: no Python-side state for the compiler to guard on)."""
    return torch.compile(agent.update) if cfg.compile else agent.update


def mean_scalars(updates: Iterable[Mapping[str, torch.Tensor | None]]) -> dict[str, torch.Tensor]:
    """The mean of each scalar over a batch's updates, still tensors (one sync per batch, at logging)."""
    sums: dict[str, torch.Tensor] = {}
    counts: dict[str, int] = {}
    for scalars in updates:
        for tag, value in scalars.items():
            if value is not None:
                sums[tag] = sums[tag] + value if tag in sums else value
                counts[tag] = counts.get(tag, 0) + 1
    return {tag: total / counts[tag] for tag, total in sums.items()}


def make_collector(cfg, env, policy, frames: int, make_train_env=None, seed: int | None = None, **kwargs):
    """TorchRL's collector over ``env`` for ``frames`` frames (None when none are left). With
    ``collector.workers`` N > 1 (or ``collector.backend=ray``), N processes or Ray actors
    (:mod:`deeprl.loops.ray_workers`) each build their share of the copies with
    ``make_train_env`` (the algorithm's, a classmethod: it pickles by reference) and step it: copy
    ``j`` of worker ``i`` is seeded ``seed + i * share + j``, where the one-process env seeds it. With
    ``collector.backend=preallocated``, deeprl's own (:mod:`deeprl.loops.preallocated`)."""
    if frames <= 0:
        return None
    device = resolve_device(cfg.device)
    common = dict(frames_per_batch=cfg.algo.frames_per_batch, total_frames=frames, device=device, storing_device=device,
                  auto_register_policy_transforms=False,  # the policies here need no extra env transforms
                  **policy_acceleration(cfg), **kwargs)
    workers = cfg.collector.workers
    if cfg.collector.backend == "preallocated":
        return PreallocatedCollector(env, policy, cfg.algo.frames_per_batch, frames, **kwargs)
    if workers == 1 and cfg.collector.backend == "local":
        return Collector(env, policy, **common)
    seed = cfg.seed if seed is None else seed
    worker_envs = [WorkerEnv(make_train_env, cfg, i, seed) for i in range(workers)]
    if cfg.collector.backend == "ray":
        from deeprl.loops.ray_workers import ray_collector

        return ray_collector(cfg, worker_envs, policy, common)
    from torchrl.weight_update import SharedMemWeightSyncScheme

    sync = {"cat_results": 0} if cfg.collector.sync else {}  # one [copies, T] batch, as one process collects it
    return Collector(
        worker_envs, policy, num_collectors=workers,
        sync=cfg.collector.sync,
        # atomic: each worker copies the weights when told (never half an optimizer step), and a dead worker's
        # missing acknowledgment times out instead of blocking the learner (the non-atomic scheme waits forever)
        weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
        # one torch thread per worker, so that N workers and the learner do not oversubscribe the cores
        backend_options={"num_sub_threads": 1, **sync}, **common,
    )


def _worker_died(what: str, frames: int) -> WorkerDied:
    return WorkerDied(f"collection {what} died at {frames} frames; the run stopped and its last checkpoint is as it "
                      "was (resume=<run directory> continues from it)")


def push_weights(collector, frames: int) -> None:
    """Send the updated policy to the collector's workers, first checking they are all alive: a
    worker killed mid-run (out of memory, a signal) stops the run with :class:`WorkerDied`."""
    dead = dead_workers(collector)
    if dead:
        collector.shutdown()
        raise _worker_died(dead, frames)
    try:
        collector.update_policy_weights_()
    except Exception as err:
        dead = dead_workers(collector) or dead_ray_worker(collector, err)
        if dead is None:
            raise
        raise _worker_died(dead, frames) from None


def dead_workers(collector) -> str | None:
    """The collector's worker processes that are gone, read off their exit codes (None: all alive).
    TorchRL closes the others as it stops them after one died: those are not counted."""
    dead = []
    for i, process in enumerate(getattr(collector, "procs", ())):
        try:
            code = process.exitcode
        except ValueError:  # closed: stopped by TorchRL, after another worker died
            continue
        if code is not None:
            dead.append(f"worker {i} (exit code {code})")
    return ", ".join(dead) or None


def dead_ray_worker(collector, err: BaseException) -> str | None:
    """The Ray workers gone after ``err`` (None: ``err`` is not a worker's death): Ray's own typed
    report, else the collector's own count of the workers that still answer (TorchRL's
    ``RayCollector.stats``, one call to each actor with a timeout). A worker that dies while its
    weights are sent surfaces as Gloo's RuntimeError, whose text is no contract; the actors are
    made without restarts (``deeprl/loops/ray_workers.py``), so a dead one stays dead and the
    count answers."""
    ray = sys.modules.get("ray")  # imported by collector.backend=ray only
    if ray is None or not hasattr(collector, "remote_collectors"):  # not a Ray collector
        return None
    if isinstance(err, ray.exceptions.RayActorError):
        return f"Ray worker ({type(err).__name__})"
    try:
        stats = collector.stats(timeout=10.0)
    except Exception:  # the collector cannot say: the error stands as it is
        return None
    if stats["workers_alive"] < stats["workers"]:
        return f"Ray worker ({stats['workers'] - stats['workers_alive']} of {stats['workers']} no longer answer)"
    return None


def collected_batches(collector, state: dict):
    """The collector's batches (none when ``collector`` is None); a worker that dies while a batch is
    gathered stops the run with :class:`WorkerDied`, as :func:`push_weights` does between batches."""
    batches = iter(collector if collector is not None else ())  # not `or`: RayCollector has no __len__ to test
    while True:
        try:
            data = next(batches)
        except StopIteration:
            return
        except Exception as err:
            dead = dead_workers(collector) or dead_ray_worker(collector, err)
            if dead is None:
                raise
            raise _worker_died(dead, state["frames"]) from None
        yield data


# A collection worker's own generators draw its exploration and its warm-up's random actions: seeded
# seed + WORKER_SEED_OFFSET + index, apart from the training process's (seed) and the eval env's (seed + 1,000,000)
WORKER_SEED_OFFSET = 2_000_000


class WorkerEnv:
    """Collection worker ``index``'s training env, built in the worker's process, which it seeds:
    TorchRL seeds a worker's env, not its Python, NumPy and torch generators, and a fresh process
    draws those from the OS."""

    def __init__(self, make_train_env, cfg, index: int, seed: int):
        self.make_train_env, self.cfg, self.index, self.seed = make_train_env, cfg, index, seed

    def __call__(self):
        seed_everything(self.seed + WORKER_SEED_OFFSET + self.index)
        share = self.cfg.env.num_envs // self.cfg.collector.workers
        return self.make_train_env(self.cfg, num_envs=share, seed=self.seed + self.index * share)
