"""Observation normalisation, for any env whose observation is one vector (``env=mujoco``,
``env=gym``): TorchRL's ``VecNormV2`` keeps a running mean and variance of the observations over all
copies and feeds the agent the standardised observation.

The statistics are a checkpoint component (:func:`checkpoint_components`), so a resumed run
continues them and ``deeprl.evaluate`` sees the same normalisation; the evaluation env shares the
training env's statistics, frozen (:func:`share_observation_statistics`); ``deeprl.export`` and
``deeprl.load`` fold them in. The replay buffer holds the observations as they were normalised when
collected."""

from __future__ import annotations

import warnings

import torch
from torchrl.envs import EnvBase, TransformedEnv, VecNormV2


def normalise_observations(env: TransformedEnv) -> None:
    """Append the running normaliser of ``env``'s observations."""
    with warnings.catch_warnings():  # "experimental for containers with non-empty batch-size":
        warnings.simplefilter("ignore")  # reduce_batch_dims is the batched use it was written for
        env.append_transform(VecNormV2(in_keys=["observation"], decay=0.99999, reduce_batch_dims=True))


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


def checkpoint_components(env: EnvBase) -> dict[str, ObservationStatistics]:
    """What a checkpoint must hold of ``env`` itself: its observation statistics, if it normalises."""
    normalizer = observation_normalizer(env)
    return {} if normalizer is None else {"observation_statistics": ObservationStatistics(normalizer)}
