"""The algorithm contract: what an algorithm module provides, and what the loops call.

An algorithm is one class in one module of ``deeprl/algos/``, a subclass of one of the four
families below, and its keys: one dataclass (:attr:`Algorithm.Config`), each key a
:func:`deeprl.config.key` with its default, its allowed values and its doc, in the config layer's
module of the same name (``deeprl/config/algos/``), where one line registers it. Hydra composes
``algo=<name>`` from the dataclass, validation reads the same fields, and the registry
(``deeprl.algos.catalogue()``) names the class by its import path, imported only where a run is built.

The loops (``deeprl/loops/``) own everything an algorithm does not decide: the collector, the
replay buffer, minibatches, evaluation, checkpoints, TensorBoard, progress, signals, divergence
and stop-on-solve. An algorithm builds its modules from ``(cfg, env, network)`` in ``__init__``,
names what its checkpoints hold, gives its behaviour and evaluation policies, and updates its
modules from a batch in :meth:`update`; an on-policy one writes only its :meth:`losses`, its
family building the actor, the critic and the advantages (``deeprl/algos/policy_gradient.py``).
What a family requires is its abstract methods: registration names any that is missing.

``update`` is a function of the batch and the modules the object holds: it returns its scalars
as tensors (no ``.item()``, no counters, no logging), so that ``compile=true`` can hand it to
``torch.compile``. The loop averages the scalars over a batch's updates and logs them once.

An algorithm's keys, the rules between them (its Config's ``check``), its ``name``, ``actions`` and
``pixel_network`` are registered in the config layer (``deeprl/config/algos/<module>.py``), which
composes and validates a config without torch; a class of deeprl's own gets those attributes from
its registration (:meth:`Algorithm.__init_subclass__`). One defined outside deeprl sets them itself
(``docs/extending.md``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Mapping

import torch
from torchrl.envs import ClipTransform

from deeprl.algos.policy_gradient import discounted_returns, generalized_advantages
from deeprl.config.algos import BOTH, entry_of
from deeprl.config.algos.families import OffPolicyConfig, OnPolicyConfig, OnPolicyLoopConfig
from deeprl.envs.from_config import seeded_envs, training_env
from deeprl.nets.actor_critic import exploring_policy, gaussian_form, greedy_policy, make_actor_critic
from deeprl.tabular.runs import course_envs

if TYPE_CHECKING:
    from omegaconf import DictConfig
    from tensordict import TensorDictBase

    from deeprl.config.files import Trust


class Algorithm(ABC):
    """The contract every algorithm keeps.

    Class attributes: ``name`` (``algo=<name>``), ``Config`` (the dataclass of its ``algo.*``
    keys), ``family`` (which loop trains it), ``pixel_network`` (the network group used on the
    pixel games when the command line names none; ``None`` keeps the MLP) and ``actions`` (the
    action spaces it learns on, ``"discrete"`` and/or ``"continuous"``: an env with others is
    refused before anything is built).
    """

    name: ClassVar[str]
    Config: ClassVar[type]
    family: ClassVar[str]
    pixel_network: ClassVar[str | None] = None
    actions: ClassVar[tuple[str, ...]] = BOTH  # the action spaces it learns on
    own_loop: ClassVar[bool] = False  # True: learn(run, env, eval_env) trains it (no collector, no network to compile)
    masks_actions: ClassVar[bool] = False  # True: on an env with an action mask, it acts and learns on valid actions only

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A class deeprl ships takes its name, actions and pixel network from its registration (one
        definition, read without torch); its family must be its registration's."""
        super().__init_subclass__(**kwargs)
        entry = entry_of(cls)
        if entry is None:
            return
        if entry.family != cls.family:
            raise TypeError(f"{cls.__qualname__} is registered as {entry.family} but subclasses the {cls.family} family")
        cls.name, cls.Config, cls.actions, cls.pixel_network = entry.name, entry.Config, entry.actions, entry.pixel_network

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        """What the run's header says it will play (``total_frames`` unless the algorithm plays otherwise)."""
        return f"{cfg.total_frames} frames"

    @classmethod
    def make_envs(cls, cfg: DictConfig) -> tuple[Any, Any]:
        """(training env, evaluation env), everything seeded from ``cfg.seed``."""
        return seeded_envs(cfg, cls.make_train_env, cls.policy_env_transforms(cfg))

    @classmethod
    def make_train_env(cls, cfg: DictConfig, num_envs: int | None = None, seed: int | None = None) -> Any:
        """The training env alone: ``num_envs`` copies (``env.num_envs``), seeded from ``seed``
        (``cfg.seed``), with :meth:`policy_env_transforms`. A collection worker (``collector.workers``)
        builds its share with it, in its own process; an algorithm that changes its training env does it here."""
        env = training_env(cfg, num_envs, seed)
        for transform in cls.policy_env_transforms(cfg):
            env.append_transform(transform)
        return env

    @classmethod
    def policy_env_transforms(cls, cfg: DictConfig) -> list:
        """TorchRL transforms that every env the policy acts in needs (a recurrent policy's
        ``InitTracker`` and hidden-state primers): the training env, the evaluation env and
        ``deeprl.evaluate``'s get them. Most policies need none."""
        return []

    def __init__(self, cfg: DictConfig, env, network=None):
        """Build the modules from the config, the env's specs and the user's ``network`` (or
        ``cfg.network``); a network that does not fit raises ConfigError. Subclasses build their
        modules after calling this."""
        self.cfg = cfg

    def read_inputs(self, env, trust: Trust) -> None:
        """Read what the config names from outside this run (an expert's run, demonstrations, a
        supervised policy), each checked against ``env`` (the training env). ``deeprl.train`` calls it after the modules
        are built and before the run directory is taken, so that one that does not fit is one line and
        leaves nothing; ``trust`` is the user's flags, which these inputs obey as a resumed run's
        directory does. Most algorithms read nothing."""

    @abstractmethod
    def checkpoint_components(self) -> dict[str, Any]:
        """Everything a checkpoint holds to resume exactly (modules, optimizers, schedules)."""

    @abstractmethod
    def eval_policy(self):
        """The greedy policy that evaluation and ``deeprl.evaluate`` run."""

    def eval_components(self) -> dict[str, Any]:
        """The checkpoint components :meth:`eval_policy` needs (``deeprl.evaluate`` loads only these)."""
        return self.checkpoint_components()


class LossTermError(TypeError):
    """A loss term that the algorithm does not declare in its ``terms``: a bug in the algorithm,
    said at its first update rather than a term silently left out of the logs."""


@dataclass(frozen=True)
class Loss:
    """The one shape of a deep algorithm's loss, what its ``losses(batch)`` returns.

    ``total`` is what the gradient step minimises, written out in the algorithm's file as the sum of
    its terms (as CleanRL writes ``loss = pg_loss - ent_coef * entropy_loss + v_loss * vf_coef``);
    ``terms`` names each of them as it enters that sum, coefficient applied (TensorBoard's
    ``loss/<name>``), and ``diagnostics`` are detached scalars the loss computed on the way
    (``train/<name>``). A term's name must be one of the class's ``terms``: another is a
    :class:`LossTermError`. The total is the sum of the terms (tested for every algorithm)."""

    total: torch.Tensor
    terms: Mapping[str, torch.Tensor]
    diagnostics: Mapping[str, torch.Tensor] = field(default_factory=dict)


class DeepAlgorithm(Algorithm):
    """What both deep families share: the loss's shape, one optimizer, a gradient step with
    clipping, and the critics' regression losses."""

    optimizer: torch.optim.Optimizer
    terms: ClassVar[tuple[str, ...]] = ()  # the names of its loss terms (some may be off by a key: PPO's entropy)

    def loss_scalars(self, loss: Loss, grad_norm: torch.Tensor | None = None) -> dict[str, torch.Tensor | None]:
        """What an update returns of ``loss``: ``loss/<term>`` for each term, ``train/<diagnostic>``,
        and ``train/grad_norm`` (None without clipping), each detached. A term the class does not
        declare raises :class:`LossTermError`."""
        unknown = [name for name in loss.terms if name not in self.terms]
        if unknown:
            raise LossTermError(f"{type(self).__name__}: loss term {unknown[0]!r} is not one of its terms "
                                f"({', '.join(self.terms) or 'none declared'}): declare it in {type(self).__name__}.terms")
        return {**{f"loss/{name}": value.detach() for name, value in loss.terms.items()},
                **{f"train/{name}": value.detach() for name, value in loss.diagnostics.items()},
                **({} if grad_norm is None else {"train/grad_norm": grad_norm})}

    @abstractmethod
    def update(self, batch: TensorDictBase) -> Mapping[str, torch.Tensor]:
        """One update of the modules from ``batch``; its scalars (``loss/...``, ``train/...``) as tensors."""

    def set_progress(self, fraction: float) -> None:
        """Schedules (learning rate, exploration, clipping) at ``fraction`` of the budget, before the batch's updates."""

    def batch_scalars(self, data: TensorDictBase) -> dict[str, Any]:
        """Scalars of a collected batch that the loop logs beside the updates' (epsilon, Q-values, ...)."""
        return {"train/lr": self.optimizer.param_groups[0]["lr"]}

    def gradient_step(self, loss: torch.Tensor, max_grad_norm: float | None,
                      optimizer: torch.optim.Optimizer | None = None) -> torch.Tensor | None:
        """Backpropagate ``loss``, clip the gradients' norm to ``max_grad_norm`` (None: no clipping)
        and step ``optimizer`` (the algorithm's one, by default); returns the norm before clipping
        (None without clipping). Only the optimizer's parameters are clipped and stepped."""
        optimizer = self.optimizer if optimizer is None else optimizer
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = None
        if max_grad_norm is not None:
            params = [p for group in optimizer.param_groups for p in group["params"]]
            grad_norm = torch.nn.utils.clip_grad_norm_(params, max_grad_norm)
        optimizer.step()
        return grad_norm

    @staticmethod
    def adam(params, lr: float, eps: float = 1e-8) -> torch.optim.Adam:
        """Adam with the fused update (one kernel for all parameters, on CPU as on CUDA): the same
        update as the per-tensor loop up to rounding, ~0.2 ms less per gradient step for the small
        networks here, where a PPO or DQN step is only 2-3 ms."""
        optimizer = torch.optim.Adam(params, lr=lr, eps=eps, fused=True)
        for group in optimizer.param_groups:  # each group's step size at the start, under torch's schedulers' name
            group["initial_lr"] = group["lr"]
        return optimizer

    @staticmethod
    def regression(prediction: torch.Tensor, target: torch.Tensor, kind: str) -> torch.Tensor:
        """A critic's loss per element: the squared error  (y - x)^2  (``l2``) or Huber's
        0.5 (y - x)^2 where |y - x| < 1, |y - x| - 0.5 beyond (``smooth_l1``: a TD error's
        gradient is bounded by 1, so one surprising transition cannot swing the network)."""
        error = target - prediction
        if kind == "l2":
            return error.square()
        size = error.abs()
        return (0.5 * error.square()).where(size < 1.0, size - 0.5)


class OffPolicyAlgorithm(DeepAlgorithm):
    """Trained by ``deeprl/loops/off_policy.py``: collector -> replay buffer -> ``updates_per_batch``
    calls of :meth:`update` on sampled minibatches (each moving the target networks too)."""

    family = "off_policy"
    update_delay: int | None = None  # every update_delay-th update is followed by delayed_update (TD3's actor)

    @abstractmethod
    def behaviour_policy(self):
        """The policy the collector runs: the actor with its exploration (epsilon-greedy, noise, sampling)."""

    @staticmethod
    def polyak(target: torch.nn.Module, online: torch.nn.Module, tau: float) -> None:
        """Soft target update (Polyak averaging): theta' <- theta' + tau (theta - theta')."""
        with torch.no_grad():
            for slow, fast in zip(target.parameters(), online.parameters()):
                slow.lerp_(fast, tau)

    def collected(self, frames: int) -> None:
        """``frames`` more frames were collected (exploration schedules step here)."""

    def delayed_update(self, batch: TensorDictBase) -> Mapping[str, torch.Tensor]:
        """The update made after every ``update_delay``-th :meth:`update`, on the same batch."""
        raise NotImplementedError(f"{self.name} sets update_delay but has no delayed_update")

    def set_progress(self, fraction: float) -> None:
        """With ``algo.lr_end``, every step size decays linearly over the budget: ``algo.lr`` to ``lr_end``
        and a group that starts elsewhere (SAC's temperature at ``alpha_lr``) in the same proportion, as
        rl-zoo's ``lin_`` schedules do. (TorchRL has no schedule; torch's count steps, not the budget.)"""
        algo = self.cfg.algo
        if algo.lr_end is None:
            return
        scale = 1.0 + (algo.lr_end / algo.lr - 1.0) * fraction
        for optimizer in (c for c in self.checkpoint_components().values() if isinstance(c, torch.optim.Optimizer)):
            for group in optimizer.param_groups:  # a checkpoint from before groups kept initial_lr: DQN's one, at lr
                group["lr"] = group.setdefault("initial_lr", algo.lr) * scale

    def replay_sampler(self):
        """The replay buffer's TorchRL sampler; None: uniform (TorchRL's default). A prioritized one
        (:class:`deeprl.run.replay_priorities.ProportionalSampler`) gets its priorities back after each update from
        the sample's ``"td_error"`` (``deeprl.run.replay_priorities.PRIORITY``), which :meth:`update` sets per
        transition; the sample carries the importance weights as ``"priority_weight"``."""
        return None

    def replayable(self, data: TensorDictBase) -> TensorDictBase | None:
        """The transitions of a collected batch ``[envs, time]`` that enter the replay buffer, flat
        ``[envs * time]`` (None: nothing yet)."""
        return data.reshape(-1)


class OnPolicyAlgorithm(DeepAlgorithm):
    """Trained by ``deeprl/loops/on_policy.py``: collector -> :meth:`advantages` over the rollout ->
    ``epochs`` passes of ``minibatches`` calls of :meth:`update`: a gradient step on the algorithm's
    own :meth:`losses`, the one method a subclass must write.

    ``__init__`` builds ``actor`` (the stochastic policy the collector runs), ``critic`` (V(s); None
    where :meth:`learns_critic` says so), ``action_spec`` (the env's, unbatched) and the optimizer.

    What a subclass may change, each point used by an algorithm here (``tests/test_contract.py``
    keeps the list to those):

    - :meth:`losses` (the one it must write): the :class:`Loss` on a minibatch (every algorithm);
    - ``advantage``: the estimator, ``gae`` or ``returns`` (REINFORCE, A2C's ``nstep``);
    - ``epochs``, ``minibatches``: passes over a batch, and minibatches per pass (PPO, PQN);
    - :meth:`make_modules`: the actor and the critic (PQN's Q-network, recurrent PPO's);
    - :meth:`learns_critic`: whether V(s) is learnt (REINFORCE without its baseline);
    - :meth:`keep`: the steps that enter the loss (REINFORCE's complete episodes);
    - :meth:`advantages`: the whole estimate, written into the rollout (PQN's Q(lambda) targets, GAIL);
    - :meth:`training_reward`: a learnt reward in the env's place (GAIL, RLHF);
    - :meth:`prepare`, :meth:`run_summary`: work before the first batch, and what ``summary.json`` adds (GAIL, RLHF);
    - ``sequences``, :meth:`collection_policy`, :meth:`state_value`, :meth:`values`: a policy with a
      hidden state (recurrent PPO);
    - ``masks_actions``: whether it takes an env's action mask (recurrent PPO's actor does not);
    - :meth:`set_progress`, :meth:`checkpoint_components`, :meth:`eval_policy`: the contract's
      schedules, checkpoint and greedy policy (PPO's clip annealing, GAIL's discriminator, PQN's argmax).

    :meth:`value` (the critic's V of observations) is a helper the losses call, not a point to change."""

    family = "on_policy"
    masks_actions = True  # the actor-critic's masked categorical (deeprl/nets/masking.py); PQN's Q-values are masked too
    advantage: str = "gae"  # gae: GAE(lambda) | returns: the discounted reward-to-go, TD(1)
    epochs: int = 1
    minibatches: int = 1

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.action_spec = env.action_spec_unbatched
        self.actor, self.critic = self.make_modules(cfg, env, network)
        self.gsde = None  # gSDE's exploration (deeprl/nets/actor_critic.py), once collection_policy built it
        if not self.learns_critic(cfg):
            self.critic = None  # nothing to learn or checkpoint
        # Adam over the actor's and the critic's parameters, eps 1e-5 as in the PPO paper's code
        modules = [self.actor] if self.critic is None else [self.actor, self.critic]
        params = dict.fromkeys(p for m in modules for p in m.parameters())  # a shared torso's once
        self.optimizer = self.adam(list(params), lr=cfg.algo.lr, eps=1e-5)

    def make_modules(self, cfg: DictConfig, env, network=None) -> tuple[Any, Any]:
        """(the policy the collector runs, the critic V(s)): the actor-critic of
        ``deeprl/nets/actor_critic.py`` (PQN's is its Q-network, epsilon-greedy, and no critic)."""
        return make_actor_critic(cfg, env, network)

    def learns_critic(self, cfg: DictConfig) -> bool:
        """Whether the algorithm learns V(s) (REINFORCE without its baseline does not)."""
        return True

    @classmethod
    def make_train_env(cls, cfg: DictConfig, num_envs: int | None = None, seed: int | None = None) -> Any:
        """The training env clips ``normal`` samples to the action bounds on their way in (TorchRL's
        ClipTransform on the inverse path): the collected batch keeps the unclipped sample, whose
        log-probability the loss compares. Evaluation's greedy policy clips its own mean."""
        env = super().make_train_env(cfg, num_envs, seed)
        spec = env.action_spec_unbatched
        if gaussian_form(cfg.algo) == "normal" and spec.domain == "continuous" and hasattr(spec.space, "low"):
            env.append_transform(ClipTransform(in_keys_inv=["action"], low=spec.space.low, high=spec.space.high))
        return env

    sequences: bool = False  # True: minibatches are whole env copies' rollouts [copies, time] (a recurrent policy's)

    def collection_policy(self):
        """What the collector runs: the actor (a recurrent critic rides along, to carry its hidden state);
        with ``algo.log_std=gsde``, gSDE's exploration on the actor's features (``gsde``), a noise matrix per rollout."""
        if self.cfg.algo.get("log_std") != "gsde" or self.action_spec.domain != "continuous":
            return self.actor
        policy = exploring_policy(self.actor)
        self.gsde = policy[-1].module
        return policy

    def value(self, observation: torch.Tensor) -> torch.Tensor:
        """V(s) of the critic for observations ``[..., *obs_shape]`` -> ``[..., 1]`` (the network
        itself: its TorchRL wrapper would overwrite the batch's ``state_value``, the values at collection)."""
        return self.critic.module(observation)

    def state_value(self, batch: TensorDictBase) -> torch.Tensor:
        """V(s) of the steps ``batch [...]`` -> ``[..., 1]``: :meth:`value` of their observations (a recurrent
        critic's also reads the hidden states the batch carries)."""
        return self.value(batch["observation"])

    def values(self, data: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
        """(V(s_t), V(s_t+1)) over the rollout ``data [envs, time]``, the latter from ``("next", "observation")``."""
        return self.state_value(data), self.state_value(data["next"])

    def prepare(self, run, env, state: dict) -> None:
        """Work done once before the first batch, in the run directory with its logger open and the
        run's components restored on resume (RLHF fits its reward model here; most do nothing)."""

    def training_reward(self, data: TensorDictBase) -> torch.Tensor:
        """The reward ``[envs, time, 1]`` the advantages are computed from: the env's. RLHF and GAIL
        put a learned one in its place; ``train/episode_return`` stays the env's return."""
        return data["next", "reward"]

    def run_summary(self) -> dict[str, Any]:
        """What the algorithm adds to ``summary.json`` (most: nothing)."""
        return {}

    def advantages(self, data: TensorDictBase) -> None:
        """Write into the rollout ``data [envs, time]``, before any update: ``state_value`` V(s_t),
        ``advantage`` A_t and ``value_target`` (what V regresses on), from :meth:`training_reward`,
        ``algo.gamma`` and, for ``gae``, ``algo.gae_lambda`` (``deeprl/algos/policy_gradient.py`` has
        the formulas)."""
        algo, after = self.cfg.algo, data["next"]
        reward, terminated, done = self.training_reward(data), after["terminated"], after["done"]
        with torch.no_grad():
            if self.critic is None:  # REINFORCE without a baseline: V = 0
                value = next_value = torch.zeros_like(reward)
            else:
                value, next_value = self.values(data)
        if self.advantage == "gae":
            advantage = generalized_advantages(reward, value, next_value, terminated, done, algo.gamma, algo.gae_lambda)
            target = advantage + value  # GAE's value target: the lambda-return
        else:
            target = discounted_returns(reward, next_value, terminated, done, algo.gamma)
            advantage = target - value  # G_t - V(s_t), or G_t itself without a critic
        data.update({"state_value": value, "advantage": advantage, "value_target": target})

    def checkpoint_components(self) -> dict[str, Any]:
        components = {"actor": self.actor, "optimizer": self.optimizer}
        if self.critic is not None:
            components["critic"] = self.critic
        return components

    def eval_policy(self):
        return greedy_policy(self.actor, self.action_spec)

    def eval_components(self) -> dict[str, Any]:
        return {"actor": self.actor}

    def set_progress(self, fraction: float) -> None:
        """The learning rate decays linearly to 0 over the budget with ``algo.anneal``. Called once per batch,
        between two rollouts: gSDE's next rollout draws its noise matrices anew."""
        for group in self.optimizer.param_groups:
            group["lr"] = self.cfg.algo.lr * (1.0 - fraction if self.cfg.algo.anneal else 1.0)
        if self.gsde is not None:
            self.gsde.redraw()

    def keep(self, data: TensorDictBase) -> torch.Tensor | None:
        """``[envs, time]`` mask of the steps that enter the loss (None: all)."""
        return None

    @abstractmethod
    def losses(self, batch: TensorDictBase) -> Loss:
        """The algorithm's :class:`Loss` on a minibatch of steps: its total, its named terms and its diagnostics."""

    def update(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        """One gradient step on :meth:`losses`' total, its norm clipped to ``algo.max_grad_norm``."""
        loss = self.losses(batch)
        return self.loss_scalars(loss, self.gradient_step(loss.total, self.cfg.algo.max_grad_norm))


class TabularAlgorithm(Algorithm):
    """A course method on a tabular MDP (planning, passive and active TD learning, bandits):
    :meth:`learn` runs it in the run directory and returns the summary."""

    family = "tabular"
    own_loop = True

    @classmethod
    def make_envs(cls, cfg: DictConfig) -> tuple[Any, Any]:
        return course_envs(cfg)

    @abstractmethod
    def learn(self, run, env, eval_env) -> dict:
        """Train (or plan) in ``run``; returns the summary written to ``summary.json``."""


class OwnLoopAlgorithm(Algorithm):
    """A method with a loop of its own that neither of the deep loops fits, on any env whose actions
    it takes: policy search (it scores whole policies by running them) and imitation (it copies an
    expert's actions). :meth:`learn` runs it in the run directory and returns the summary. Its envs
    are the deep agents' (the training env and a separate evaluation env); an algorithm that needs a
    training env of another size builds it in :meth:`make_train_env`."""

    family = "own_loop"
    own_loop = True

    @abstractmethod
    def learn(self, run, env, eval_env) -> dict:
        """Train in ``run``; returns the summary written to ``summary.json``."""


__all__ = ["Algorithm", "DeepAlgorithm", "Loss", "LossTermError", "OffPolicyAlgorithm", "OffPolicyConfig", "OnPolicyAlgorithm",
           "OnPolicyConfig", "OnPolicyLoopConfig", "OwnLoopAlgorithm", "TabularAlgorithm"]
