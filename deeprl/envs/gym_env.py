"""``env=gym``: any Gymnasium env, registered (``env.id``) or the user's own (``env.make``), its
``env.num_envs`` copies in one of Gymnasium's vector envs, through TorchRL's ``GymWrapper``.

The vector env autoresets in the same step (``AutoresetMode.SAME_STEP``): a step that ends an
episode returns its true final observation in ``("next", "observation")``, so a truncated
transition bootstraps from the state it reached, not from the next episode's first one, and
``terminated`` and ``truncated`` come apart from Gymnasium's own flags. Float64 observations are
cast to float32 (``DoubleToFloat``), and ``env.normalize_observations`` standardises them
(:mod:`deeprl.envs.normalisation`). Which algorithms take the env is read off its spaces as it is
built (:mod:`deeprl.envs.spaces`)."""

from __future__ import annotations

import functools

import gymnasium as gym
from torchrl.envs import DoubleToFloat, EnvBase, GymWrapper, SerialEnv, TransformedEnv

from deeprl.config import ConfigError
from deeprl.config.gym_ids import import_modules, made_env
from deeprl.envs.normalisation import normalise_observations

VECTOR_ENVS = {"sync": gym.vector.SyncVectorEnv, "async": gym.vector.AsyncVectorEnv}


def build(num_envs: int, device: str, id: str | None, make: str | None, kwargs: dict, imports: str | None,
          vectorization: str, max_episode_steps: int | None, normalize_observations: bool) -> tuple[EnvBase, None]:
    """``num_envs`` copies of the env (registered in deeprl.config.envs): Gymnasium's TimeLimit
    truncates (the spec's, or ``max_episode_steps``'s), so make_env adds no limit of its own."""
    import_modules(imports)
    one = functools.partial(made_env, id, make, dict(kwargs), max_episode_steps)
    probe = one()  # in this process: a factory that raises is one line here, not a worker's traceback
    if isinstance(probe, EnvBase):  # a TorchRL env of the user's: TorchRL batches its copies
        probe.close()
        if probe.batch_size:
            raise ConfigError(f"env.make: expected a gymnasium.Env or an unbatched TorchRL env (env.num_envs makes "
                              f"the copies), got a TorchRL env of batch size {list(probe.batch_size)}")
        env = TransformedEnv(SerialEnv(num_envs, one, device=device))
    elif isinstance(probe, gym.Env):
        probe.close()
        vector = VECTOR_ENVS[vectorization]([one] * num_envs, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
        base = GymWrapper(vector, device=device)
        env = base if isinstance(base, TransformedEnv) else TransformedEnv(base)
    else:
        raise ConfigError(f"env.make: expected a factory that returns a gymnasium.Env, got a {type(probe).__name__}")
    env.append_transform(DoubleToFloat())
    if normalize_observations:
        normalise_observations(env)
    return env, None
