"""What the policy-gradient family (REINFORCE, A2C, PPO) computes alike, written once: the
returns and advantages each reads, the standardised advantage, the policy's entropy and the
critic's regression. Each algorithm's own loss is in its module; these are its ingredients.

Every function takes a rollout ``[envs, time, 1]`` (or a minibatch of its steps) as plain
tensors. Termination vs truncation: ``terminated`` stops the bootstrap (the episode really ended,
V = 0 beyond it); ``done`` (terminated or truncated) only cuts one episode from the next, so a
time-limit truncation, and the rollout's last step, still bootstrap from V of the state reached.

TorchRL's GAE and TD(1) estimators (``torchrl.objectives.value``) are these functions' oracle in
``tests/test_oracles.py``; here they stay loops over time, one line per formula.
"""

from __future__ import annotations

import torch


def discounted_returns(reward: torch.Tensor, next_value: torch.Tensor, terminated: torch.Tensor,
                       done: torch.Tensor, gamma: float) -> torch.Tensor:
    """The reward-to-go  G_t = r_t + gamma (1 - terminated_t) G_t+1  over each copy's ``[time]``
    axis (dim -2), where G_t+1 is V(s_t+1) wherever the episode or the rollout ends at t (TD(1),
    Monte Carlo up to a truncation, bootstrapped there). ``next_value`` is V(s_t+1) at every step."""
    not_terminated = (~terminated).to(reward.dtype)
    returns = reward.new_empty(reward.shape)
    future = next_value[..., -1, :]  # the rollout's end: bootstrap from V(s_T)
    for t in reversed(range(reward.shape[-2])):
        if t < reward.shape[-2] - 1:
            future = next_value[..., t, :].where(done[..., t, :], future)  # an episode ended at t: V(s_t+1)
        future = reward[..., t, :] + gamma * not_terminated[..., t, :] * future
        returns[..., t, :] = future
    return returns


def generalized_advantages(reward: torch.Tensor, value: torch.Tensor, next_value: torch.Tensor,
                           terminated: torch.Tensor, done: torch.Tensor, gamma: float, lmbda: float) -> torch.Tensor:
    """GAE(lambda) (Schulman et al., 2016) over each copy's ``[time]`` axis (dim -2):
    delta_t = r_t + gamma (1 - terminated_t) V(s_t+1) - V(s_t),  A_t = delta_t + gamma lambda (1 - done_t) A_t+1.
    lambda = 1 gives G_t - V(s_t), lambda = 0 the one-step TD error."""
    not_terminated, not_done = (~terminated).to(reward.dtype), (~done).to(reward.dtype)
    delta = reward + gamma * not_terminated * next_value - value
    advantages = reward.new_empty(reward.shape)
    running = reward.new_zeros(reward[..., -1, :].shape)
    for t in reversed(range(reward.shape[-2])):
        running = delta[..., t, :] + gamma * lmbda * not_done[..., t, :] * running
        advantages[..., t, :] = running
    return advantages


def standardised(advantage: torch.Tensor) -> torch.Tensor:
    """(A - mean A) / std A over the steps given: the minibatch the update is made on. One meaning
    for the family's ``algo.normalize_advantage``: per minibatch, as in PPO's reference code; A2C
    and REINFORCE make one update per batch, so theirs is the whole batch. (The floor 1e-6 is
    float32's resolution, TorchRL's too: a batch of equal advantages stays finite; one step has no
    spread to divide by and stays as it is.)"""
    if advantage.numel() < 2:
        return advantage
    return (advantage - advantage.mean()) / advantage.std().clamp_min(1e-6)


def rsample_with_log_prob(dist: torch.distributions.Distribution) -> tuple[torch.Tensor, torch.Tensor]:
    """A reparameterised sample a ~ pi(.|s) and its log pi(a|s). A tanh-squashed Gaussian (TorchRL's
    TanhNormal) scores the Gaussian value it drew: recovering it from the action by atanh is wrong
    once tanh saturates in float32, and the log-probability with it."""
    if hasattr(dist, "rsample_and_log_prob"):
        return dist.rsample_and_log_prob()
    action = dist.rsample()
    return action, dist.log_prob(action)


def entropy(dist: torch.distributions.Distribution) -> torch.Tensor:
    """H[pi(.|s)] per step: exact where the distribution has a formula (categorical, Gaussian); else
    one reparameterised sample's  -log pi(a|s),  an unbiased estimate (a tanh-squashed Gaussian)."""
    try:
        return dist.entropy()
    except NotImplementedError:
        return -rsample_with_log_prob(dist)[1]
