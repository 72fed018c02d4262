"""A run's envs built from its config: the training env (``env.num_envs`` copies) and the
evaluation env (``eval.episodes`` copies, seeded apart), with the env-specific keys each takes."""

from __future__ import annotations

from omegaconf import DictConfig
from torchrl.envs import EnvBase

from deeprl.config import resolve_device
from deeprl.envs import env_kwargs, make_env, share_observation_statistics
from deeprl.seeding import seed_everything


def training_env(cfg: DictConfig, num_envs: int | None = None, seed: int | None = None) -> EnvBase:
    """The training env: ``num_envs`` copies (default ``env.num_envs``), copy ``i`` seeded ``seed + i``
    (default ``cfg.seed``): a collection worker builds its share of the copies with this."""
    return make_env(cfg.env.name, num_envs or cfg.env.num_envs, resolve_device(cfg.device),
                    seed=cfg.seed if seed is None else seed, **env_kwargs(cfg.env))


def seeded_envs(cfg: DictConfig, make_train_env=None, policy_transforms: list = ()) -> tuple[EnvBase, EnvBase]:
    """Seed everything from ``cfg.seed``; the training env (``make_train_env(cfg)``, default
    :func:`training_env`) and a separate evaluation env (one copy per evaluation episode, seeded
    away from the training env's seeds), with the ``policy_transforms`` the policy needs."""
    seed_everything(cfg.seed)
    env = (make_train_env or training_env)(cfg)
    eval_env = make_env(cfg.env.name, cfg.eval.episodes, resolve_device(cfg.device), seed=cfg.seed + cfg.eval.seed_offset,
                        **evaluation_env_kwargs(cfg.env))
    for transform in policy_transforms:
        eval_env.append_transform(transform)
    share_observation_statistics(env, eval_env)  # a normalising env's running statistics, frozen in eval_env
    return env, eval_env


def evaluation_env_kwargs(env_cfg) -> dict:
    """The env parameters of an evaluation env (here and in ``deeprl.evaluate``): whole episodes and
    the task's own rewards, whatever the training env changes for the learner."""
    params = env_kwargs(env_cfg)
    if "life_loss_terminal" in params:  # a lost life ends an episode in training only
        params["life_loss_terminal"] = False
    if "reward_scale" in params:  # the learner's reward scale; returns stay in the task's units
        params["reward_scale"] = 1.0
    if "normalize_rewards" in params:  # the same: the evaluation env scores in the task's rewards
        params["normalize_rewards"] = False
    if "parallel" in params:  # evaluation copies step in the run's process (one per episode: many processes else)
        params["parallel"] = False
    return params
