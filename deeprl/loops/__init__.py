"""The deep agents' training loops, written once per family (``deeprl/algos/contract.py`` says what
each calls): ``off_policy`` (collector -> replay buffer -> updates on samples) and ``on_policy``
(collector -> advantages -> epochs of minibatch updates). :func:`train` picks the loop of an
algorithm's family; a tabular method runs its own ``learn`` on the same bookkeeping."""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Mapping

import torch
from torchrl.collectors import Collector

from deeprl.config import policy_acceleration, resolve_device
from deeprl.envs.course import COURSE_MDPS

FAMILIES = {"off_policy": "deeprl.loops.off_policy", "on_policy": "deeprl.loops.on_policy"}


def train(agent, run, env, eval_env) -> dict:
    """Train ``agent`` (built on ``env``) in ``run`` with its family's loop; returns the summary."""
    return importlib.import_module(FAMILIES[agent.family]).train(agent, run, env, eval_env)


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


def make_collector(cfg, env, policy, frames: int, **kwargs):
    """TorchRL's collector over ``env`` for ``frames`` frames (None when none are left)."""
    if frames <= 0:
        return None
    device = resolve_device(cfg.device)
    return Collector(
        env, policy, frames_per_batch=cfg.algo.frames_per_batch, total_frames=frames, device=device,
        storing_device=device,
        auto_register_policy_transforms=False,  # the policies here need no extra env transforms
        **policy_acceleration(cfg), **kwargs,
    )


def course_scorer(cfg):
    """On a course MDP, the scorer of a greedy policy against value iteration's; None elsewhere."""
    if cfg.env.name not in COURSE_MDPS:
        return None
    from deeprl.tabular.runs import CourseScorer  # it draws with matplotlib: loaded for course MDPs only

    return CourseScorer(cfg)
