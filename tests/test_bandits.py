"""k-armed bandits: the deck's update rules exactly, and the testbed's known behaviour."""

import pytest
import torch

from deeprl.tabular import bandit_testbed, select_actions, update_estimates


def test_sample_average_update_is_the_running_mean():
    rewards = torch.tensor([1.0, 0.0, 4.0, -2.0, 3.5])
    Q, N = torch.zeros(1, 3), torch.zeros(1, 3)
    for r in rewards:
        update_estimates(Q, N, torch.tensor([2]), r.view(1))
    assert Q[0, 2].item() == pytest.approx(rewards.mean().item())
    assert N.tolist() == [[0, 0, 5]] and Q[0, :2].tolist() == [0, 0]


def test_constant_step_size_update_weighs_old_and_new():
    """Q <- Q + alpha [r - Q] = (1 - alpha) Q + alpha r."""
    Q, N = torch.tensor([[2.0, 0.0]]), torch.zeros(1, 2)
    update_estimates(Q, N, torch.tensor([0]), torch.tensor([10.0]), step_size=0.1)
    assert Q[0, 0].item() == pytest.approx(0.9 * 2.0 + 0.1 * 10.0)  # 2.8


def test_bad_step_size_and_epsilon_are_refused():
    with pytest.raises(ValueError, match=r"step_size: expected a number in \(0, 1\] or None"):
        update_estimates(torch.zeros(1, 2), torch.zeros(1, 2), torch.tensor([0]), torch.tensor([1.0]), step_size=-0.1)
    with pytest.raises(ValueError, match=r"epsilon: expected a probability in \[0, 1\], got 1.5"):
        bandit_testbed(epsilon=1.5, runs=2, steps=2)
    with pytest.raises(ValueError, match="selection: expected one of"):
        bandit_testbed(selection="oracle", runs=2, steps=2)


@pytest.mark.slow
def test_epsilon_greedy_beats_greedy_on_the_testbed():
    greedy = bandit_testbed(epsilon=0.0, runs=2000, steps=1000, seed=0)
    eps = bandit_testbed(epsilon=0.1, runs=2000, steps=1000, seed=0)
    late = slice(500, None)
    assert eps["avg_reward"][late].mean() > greedy["avg_reward"][late].mean() + 0.1
    # Sutton & Barto fig. 2.2: greedy finds the best arm in about a third of runs, eps=0.1 in ~80%
    assert greedy["optimal_action"][late].mean() < 0.45
    assert eps["optimal_action"][-100:].mean() > 0.7


def test_ucb_tries_every_arm_once_first():
    Q, N = torch.zeros(4, 5), torch.zeros(4, 5)
    gen = torch.Generator().manual_seed(0)
    for t in range(1, 6):
        action = select_actions(Q, N, t, "ucb", gen)
        update_estimates(Q, N, action, torch.randn(4, generator=gen))
    assert (N == 1).all()


@pytest.mark.slow
def test_constant_step_size_tracks_a_non_stationary_bandit():
    kwargs = dict(epsilon=0.1, runs=500, steps=5000, seed=1, stationary=False)
    average = bandit_testbed(**kwargs)
    constant = bandit_testbed(step_size=0.1, **kwargs)
    assert constant["optimal_action"][-1000:].mean() > average["optimal_action"][-1000:].mean() + 0.1


def test_testbed_is_seeded():
    a = bandit_testbed(epsilon=0.1, runs=50, steps=50, seed=3)
    b = bandit_testbed(epsilon=0.1, runs=50, steps=50, seed=3)
    c = bandit_testbed(epsilon=0.1, runs=50, steps=50, seed=4)
    assert torch.equal(a["avg_reward"], b["avg_reward"]) and not torch.equal(a["avg_reward"], c["avg_reward"])
