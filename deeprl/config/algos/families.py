"""The keys each deep loop reads, shared by every algorithm it trains (their keys dataclasses
subclass these), and the rules between them. ``deeprl.algos.contract`` re-exports them for an
algorithm written outside deeprl."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.envs import action_kind
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, ConfigError, Rule, key


@dataclass
class OffPolicyConfig:
    """The off-policy loop's keys (``deeprl/loops/off_policy.py``), shared by every algorithm it trains."""

    frames_per_batch: int = key(64, INT(1), "frames collected between rounds of gradient steps")
    updates_per_batch: int = key(16, INT(1), "gradient steps per collected batch")
    batch_size: int = key(128, INT(1), "transitions per gradient step")
    buffer_size: int = key(100_000, INT(1), "replay buffer capacity (transitions)")
    warmup_frames: int = key(1000, INT(0), "uniform-random actions before learning starts")
    lr_end: float | None = key(None, Rule("float_or_null", 0.0),
                               "decay lr linearly to this over total_frames, any other step size in proportion (null: constant)")

    @classmethod
    def check(cls, cfg) -> None:
        a = cfg.algo
        if a.batch_size > a.buffer_size:
            raise ConfigError(f"algo.batch_size: expected <= algo.buffer_size ({a.buffer_size}), got {a.batch_size}")
        if cfg.total_frames <= a.warmup_frames:
            raise ConfigError(f"total_frames: expected > algo.warmup_frames ({a.warmup_frames}) so that learning "
                              f"starts, got {cfg.total_frames}")
        if a.frames_per_batch % cfg.env.num_envs:
            raise ConfigError(f"algo.frames_per_batch: expected a multiple of env.num_envs ({cfg.env.num_envs}), "
                              f"got {a.frames_per_batch}")
        if a.lr_end is not None and "lr" not in a:  # an algorithm of one's own without the step size it decays from
            raise ConfigError(f"algo.lr_end: expected null for {a.name}, which has no algo.lr, got {a.lr_end}")


@dataclass
class OnPolicyLoopConfig:
    """The on-policy loop's keys (``deeprl/loops/on_policy.py``): what every algorithm it trains reads (PQN's are these alone)."""

    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size (annealed linearly to 0 with anneal=true)")
    gamma: float = key(0.99, UNIT, "discount")
    frames_per_batch: int = key(1024, INT(1), "frames collected per update round, summed over env copies")
    anneal: bool = key(True, BOOL, "linear lr decay to 0 over total_frames")
    max_grad_norm: float = key(0.5, FLOAT(0.0, low_open=True), "clip the gradient norm")

    @classmethod
    def check(cls, cfg) -> None:
        if cfg.algo.frames_per_batch % cfg.env.num_envs:
            raise ConfigError(f"algo.frames_per_batch: expected a multiple of env.num_envs ({cfg.env.num_envs}), "
                              f"got {cfg.algo.frames_per_batch}")


@dataclass
class OnPolicyConfig(OnPolicyLoopConfig):
    """The loop's keys and the actor-critic's (``deeprl/nets/actor_critic.py``), shared by the policy-gradient family."""

    normalize_advantage: bool = key(True, BOOL, "standardise the advantages within each minibatch (the update's steps)")
    init: str = key("torch", CHOICE("torch", "orthogonal"),
                    "torch (layers' own defaults) | orthogonal (gain sqrt 2; policy output 0.01, value output 1)")
    shared_torso: bool = key(False, BOOL, "true: one torso (network, torso_features outputs) feeds both heads")
    torso_features: int = key(64, INT(1), "the shared torso's outputs")
    distribution: str = key("auto", CHOICE("auto", "categorical", "one_hot_categorical", "tanh_normal", "normal"),
                            "auto (categorical for discrete actions, tanh_normal for continuous) | categorical | "
                            "one_hot_categorical | tanh_normal (a Gaussian squashed into the action bounds) | "
                            "normal (a Gaussian, its samples clipped to the bounds)")
    log_std: str = key("state_independent", CHOICE("state_independent", "state_dependent", "gsde"),
                       "a Gaussian's log std: a learned vector | the network's second half of outputs | gsde: "
                       "a learned matrix on the network's last hidden features, exploring smoothly over a rollout")
    log_std_init: float = key(0.0, FLOAT(), "the learned log std at the start (state_independent's vector, gsde's matrix)")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        distribution, kind = cfg.algo.distribution, action_kind(cfg.env.name)
        fits = {"discrete": ("categorical", "one_hot_categorical"), "continuous": ("tanh_normal", "normal")}
        if kind is not None and distribution != "auto" and distribution not in fits[kind]:
            needs = "continuous" if kind == "discrete" else "discrete"
            raise ConfigError(f"algo.distribution: {distribution!r} needs {needs} actions; {cfg.env.name}'s are {kind}: "
                              f"use auto, {' or '.join(fits[kind])}")
        if cfg.algo.log_std == "gsde" and distribution not in ("auto", "normal"):  # SB3's PPO form: unsquashed, clipped
            raise ConfigError(f"algo.distribution: log_std=gsde explores around an unsquashed Gaussian: expected auto or "
                              f"normal, got {distribution!r}")
        if cfg.algo.log_std == "gsde" and (cfg.collector.workers > 1 or cfg.collector.backend != "local"):
            # the noise matrices are redrawn between rollouts in this process; a worker's copy of the policy never is
            raise ConfigError(f"collector.workers: log_std=gsde redraws its noise in the training process: expected 1 "
                              f"with the local backend, got {cfg.collector.workers} ({cfg.collector.backend})")


def check_minibatches(cfg) -> None:
    """``algo.minibatch_size`` divides ``algo.frames_per_batch`` (PPO's and PQN's epochs of minibatches)."""
    a = cfg.algo
    if a.minibatch_size > a.frames_per_batch or a.frames_per_batch % a.minibatch_size:
        raise ConfigError(f"algo.minibatch_size: expected a divisor of algo.frames_per_batch ({a.frames_per_batch}), "
                          f"got {a.minibatch_size}")


__all__ = ["OffPolicyConfig", "OnPolicyConfig", "OnPolicyLoopConfig", "check_minibatches"]
