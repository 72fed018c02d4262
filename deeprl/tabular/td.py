"""Temporal-difference update rules (*Module 4: Reinforcement Learning*, 4.3-4.4), batched over transitions.

Each rule takes tensors of transitions (one entry per environment copy) and updates the table
in place. When k transitions of one call hit the same entry, it moves toward their mean target
by 1 - (1 - alpha)^k: what k one-at-a-time updates toward that target would do, so many env
copies never overshoot. ``alpha`` is a number or one step size per transition (e.g. 1/N(s, a)).
``terminated`` transitions do not bootstrap; truncated ones are passed as not terminated, so
they do. Each returns the TD errors (the "surprise" delta).
"""

from __future__ import annotations

import torch


def _check(alpha, gamma: float) -> None:
    a = torch.as_tensor(alpha)
    if not bool(((a > 0) & (a <= 1)).all()):
        bad = alpha if a.ndim == 0 else a[~((a > 0) & (a <= 1))][0].item()
        raise ValueError(f"alpha: expected a step size in (0, 1], got {bad}")
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma: expected a discount in [0, 1], got {gamma}")


def _as(x, like: torch.Tensor, dtype=None) -> torch.Tensor:
    return torch.as_tensor(x, dtype=dtype or like.dtype, device=like.device).reshape(-1)


def td0_update(U, s, r, s_next, alpha: float, gamma: float, terminated=False) -> torch.Tensor:
    """U(s) <- U(s) + alpha [r + gamma U(s') - U(s)]  (passive TD(0))."""
    _check(alpha, gamma)
    s, s_next = _as(s, U, torch.long), _as(s_next, U, torch.long)
    r, done = _as(r, U), _as(terminated, U, torch.bool).expand(s.shape)
    target = r + gamma * torch.where(done, torch.zeros_like(r), U[s_next])
    delta = target - U[s]
    _apply(U, (s,), delta, alpha)
    return delta


def _apply(table: torch.Tensor, index: tuple, delta: torch.Tensor, alpha) -> None:
    """table[index] += (1 - (1 - alpha)^k) * mean delta, k = hits of each entry in this call."""
    hits = torch.zeros_like(table).index_put_(index, torch.ones_like(delta), accumulate=True)
    total = torch.zeros_like(table).index_put_(index, delta, accumulate=True)
    step = torch.zeros_like(table).index_put_(index, torch.as_tensor(alpha, dtype=table.dtype, device=table.device).expand_as(delta))
    touched = hits > 0
    rate = 1 - (1 - step[touched]) ** hits[touched]
    table[touched] += rate * total[touched] / hits[touched]


def _transitions(Q, s, a, r, s_next, terminated):
    s, a, s_next = (_as(x, Q, torch.long) for x in (s, a, s_next))
    return s, a, _as(r, Q), s_next, _as(terminated, Q, torch.bool).expand(s.shape)


def _q_update(Q, s, a, r, next_value, alpha, done) -> torch.Tensor:
    target = r + torch.where(done, torch.zeros_like(r), next_value)
    delta = target - Q[s, a]
    _apply(Q, (s, a), delta, alpha)
    return delta


def q_learning_update(Q, s, a, r, s_next, alpha: float, gamma: float, terminated=False) -> torch.Tensor:
    """Q(s,a) <- Q(s,a) + alpha [r + gamma max_a' Q(s',a') - Q(s,a)]  (off-policy)."""
    _check(alpha, gamma)
    s, a, r, s_next, done = _transitions(Q, s, a, r, s_next, terminated)
    return _q_update(Q, s, a, r, gamma * Q[s_next].max(-1).values, alpha, done)


def sarsa_update(Q, s, a, r, s_next, a_next, alpha: float, gamma: float, terminated=False) -> torch.Tensor:
    """Q(s,a) <- Q(s,a) + alpha [r + gamma Q(s',a') - Q(s,a)] with a' the action actually taken."""
    _check(alpha, gamma)
    s, a, r, s_next, done = _transitions(Q, s, a, r, s_next, terminated)
    a_next = _as(a_next, Q, torch.long)
    return _q_update(Q, s, a, r, gamma * Q[s_next, a_next], alpha, done)


def expected_sarsa_update(Q, s, a, r, s_next, next_probs, alpha: float, gamma: float, terminated=False) -> torch.Tensor:
    """Q(s,a) <- Q(s,a) + alpha [r + gamma sum_a' pi(a'|s') Q(s',a') - Q(s,a)]."""
    _check(alpha, gamma)
    s, a, r, s_next, done = _transitions(Q, s, a, r, s_next, terminated)
    probs = torch.as_tensor(next_probs, dtype=Q.dtype).reshape(s.shape[0], Q.shape[1])
    # an action outside A(s') has pi = 0 and Q = -inf: it adds nothing
    return _q_update(Q, s, a, r, gamma * torch.where(probs > 0, probs * Q[s_next], 0.0).sum(-1), alpha, done)


def linear_q_update(w: torch.Tensor, features: torch.Tensor, Q: torch.Tensor, s, a, r, s_next, alpha, gamma: float,
                    terminated=False) -> torch.Tensor:
    """Approximate Q-learning with Q(s, a) = w . f(s, a): blame the features that were on,

        delta = r + gamma max_a' Q(s', a') - Q(s, a),    w_i <- w_i + alpha delta f_i(s, a),

    one step for a batch of transitions on the mean of their semi-gradients (``alpha``: a number, or
    one per transition). ``Q`` is w . f over every (s, a), read for the targets; ``w`` is updated in
    place and the TD errors returned."""
    _check(alpha, gamma)
    s, a, s_next = (_as(x, w, torch.long) for x in (s, a, s_next))
    r, done = _as(r, w), _as(terminated, w, torch.bool).expand(s.shape)
    target = r + gamma * torch.where(done, torch.zeros_like(r), Q[s_next].max(-1).values)
    delta = target - Q[s, a]
    rate = torch.as_tensor(alpha, dtype=w.dtype).reshape(-1, 1)
    w += (rate * delta[:, None] * features[s, a]).mean(0)
    return delta
