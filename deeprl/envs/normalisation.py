"""Observation and reward normalisation (``env=mujoco``, ``env=gym``). Observations: TorchRL's
``VecNormV2`` keeps a running mean and variance of the observations over all copies and feeds the
agent the standardised observation. Rewards: :class:`ReturnScaling` divides the learner's reward by
the running standard deviation of the discounted return, as SB3's ``VecNormalize`` does.

The statistics are a checkpoint component (:func:`checkpoint_components`), so a resumed run
continues them and ``deeprl.evaluate`` sees the same normalisation; the evaluation env shares the
training env's statistics, frozen (:func:`share_observation_statistics`); ``deeprl.export`` and
``deeprl.load`` fold them in. The replay buffer holds the observations as they were normalised when
collected. The reward statistics are a checkpoint component too (``reward_statistics``); the
evaluation env does not scale (returns stay in the task's units)."""

from __future__ import annotations

import warnings

import torch
from torchrl.envs import EnvBase, Transform, TransformedEnv, VecNormV2

# SB3's VecNormalize's discount for the running return, and its clip of a scaled reward
RETURN_GAMMA, REWARD_CLIP, EPSILON = 0.99, 10.0, 1e-8


def normalise_observations(env: TransformedEnv) -> None:
    """Append the running normaliser of ``env``'s observations."""
    with warnings.catch_warnings():  # "experimental for containers with non-empty batch-size":
        warnings.simplefilter("ignore")  # reduce_batch_dims is the batched use it was written for
        env.append_transform(VecNormV2(in_keys=["observation"], decay=0.99999, reduce_batch_dims=True))


class ReturnScaling(Transform):
    """The learner's reward divided by the running standard deviation of each copy's discounted
    return, ``r / sqrt(Var[G] + eps)`` with ``G_t = gamma G_{t-1} + r_t`` (reset at every episode's
    end), clipped to +-10: SB3's ``VecNormalize(norm_reward=True)``, the "reward scaling" of Engstrom
    et al. (2020). Scaled, not shifted: a shift would change what living longer is worth. Written
    here because TorchRL's ``VecNormV2`` standardises the reward itself (its mean subtracted) and
    ``RewardScaling`` takes fixed numbers. The variance is pooled over all copies (Chan et al.'s
    parallel update, as SB3's RunningMeanStd); ``frozen``: used, not updated."""

    def __init__(self, copies: int, gamma: float = RETURN_GAMMA):
        super().__init__(in_keys=["reward"], out_keys=["reward"])
        self.gamma, self.frozen = gamma, False
        self.register_buffer("returns", torch.zeros(copies, dtype=torch.float64))
        self.register_buffer("mean", torch.zeros((), dtype=torch.float64))
        self.register_buffer("var", torch.ones((), dtype=torch.float64))
        self.register_buffer("count", torch.full((), 1e-4, dtype=torch.float64))  # SB3's prior count

    def _step(self, tensordict, next_tensordict):
        reward = next_tensordict["reward"]
        returns = self.returns * self.gamma + reward.reshape(-1).double()
        if not self.frozen:
            self._update(returns)
        done = next_tensordict["done"].reshape(-1)
        self.returns.copy_(torch.where(done, torch.zeros_like(returns), returns))
        scaled = reward / torch.sqrt(self.var + EPSILON).to(reward.dtype)
        next_tensordict["reward"] = scaled.clamp(-REWARD_CLIP, REWARD_CLIP)
        return next_tensordict

    def _update(self, batch: torch.Tensor) -> None:
        """The pooled mean and variance with ``batch``'s (one return per copy) merged in."""
        batch_mean, batch_var, n = batch.mean(), batch.var(unbiased=False), batch.numel()
        total = self.count + n
        delta = batch_mean - self.mean
        self.var.copy_((self.var * self.count + batch_var * n + delta ** 2 * self.count * n / total) / total)
        self.mean.add_(delta * n / total)
        self.count.copy_(total)

    def _reset(self, tensordict, tensordict_reset):
        return tensordict_reset


def normalise_rewards(env: TransformedEnv) -> None:
    """Append :class:`ReturnScaling` of the learner's reward, after the env's ``RewardSum``."""
    env.append_transform(ReturnScaling(env.batch_size.numel()))


def observation_normalizer(env: EnvBase) -> VecNormV2 | None:
    """``env``'s observation normaliser, or None where it does not normalise."""
    transforms = env.transform if isinstance(env, TransformedEnv) else []
    return next((t for t in transforms if isinstance(t, VecNormV2)), None)


def share_observation_statistics(source: EnvBase, target: EnvBase) -> None:
    """``target`` (the evaluation env) normalises with ``source``'s running statistics, the same
    tensors (updated in place as ``source`` steps), and never updates them itself."""
    ours, theirs = observation_normalizer(source), observation_normalizer(target)
    if ours is not None and theirs is not None:
        theirs.set_extra_state(ours.get_extra_state())  # wraps the same tensors, copies nothing
        theirs.freeze()


def freeze_observation_statistics(env: EnvBase) -> None:
    """``env`` stops updating its observation statistics (evaluation of a loaded checkpoint)."""
    normalizer = observation_normalizer(env)
    if normalizer is not None:
        normalizer.freeze()


class ObservationStatistics:
    """The observation normaliser's statistics as a checkpoint component. It loads in place: an
    env that shares the tensors (the evaluation env) sees the loaded values too, where VecNormV2's
    own ``load_state_dict`` would swap in new tensors."""

    def __init__(self, normalizer: VecNormV2):
        self.normalizer = normalizer

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {k: v.clone() for k, v in self.normalizer.get_extra_state().items()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        live = self.normalizer.get_extra_state()
        if set(live) != set(state):
            raise ValueError(f"observation statistics: expected {sorted(live)}, got {sorted(state)}")
        for k, tensor in live.items():
            tensor.copy_(state[k])


def checkpoint_components(env: EnvBase) -> dict:
    """What a checkpoint must hold of ``env`` itself: its observation statistics, if it normalises
    them, and its reward statistics (each copy's running return included, so a resume goes on exactly)."""
    normalizer = observation_normalizer(env)
    components = {} if normalizer is None else {"observation_statistics": ObservationStatistics(normalizer)}
    transforms = env.transform if isinstance(env, TransformedEnv) else []
    scaling = next((t for t in transforms if isinstance(t, ReturnScaling)), None)
    if scaling is not None:
        components["reward_statistics"] = scaling  # an nn.Module: its buffers are its state_dict
    return components
