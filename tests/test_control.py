"""TD control on the batched envs: convergence to the value-iteration policy, and the math of
batched updates, linear features and truncation."""

import pytest
import torch

from deeprl.envs import make_env, make_mdp
from deeprl.tabular import value_iteration
from deeprl.tabular.control import Explorer, grid_features, one_hot_features, td_control
from deeprl.tabular.planning import policy_gap
from deeprl.tabular.td import q_learning_update


def _learn(method, seed=0, frames=300_000, **env_params):
    env = make_env("gridworld", num_envs=256, seed=seed, **env_params)
    state = td_control(env, method, frames, alpha=1.0, alpha_schedule="visits", gamma=0.9,
                       explorer=Explorer(epsilon_schedule="glie", glie_c=1.0), seed=seed)
    return state["Q"]


@pytest.mark.slow
def test_q_learning_with_glie_reaches_the_value_iteration_policy():
    Q = _learn("qlearning")
    mdp = make_mdp("gridworld")
    U, _ = value_iteration(mdp, 0.9)
    gap = policy_gap(mdp, Q.argmax(-1), 0.9)
    assert gap["optimal_action_fraction"] == 1.0 and gap["return_gap"] == 0.0
    live = ~mdp.terminal
    assert (Q.max(-1).values - U)[live].abs().max() < 0.05


@pytest.mark.slow
def test_sarsa_with_glie_reaches_the_value_iteration_policy():
    """On-policy: SARSA learns the values of the exploring policy, so it needs every state
    visited while epsilon is already small; exploring starts give that within the budget."""
    Q = _learn("sarsa", start="any")
    gap = policy_gap(make_mdp("gridworld"), Q.argmax(-1), 0.9)
    assert gap["optimal_action_fraction"] == 1.0


def test_many_copies_on_one_entry_move_it_as_k_sequential_updates():
    Q = torch.zeros(2, 1, dtype=torch.float64)
    k, alpha = 4, 0.5
    q_learning_update(Q, torch.zeros(k, dtype=torch.long), torch.zeros(k, dtype=torch.long), torch.ones(k),
                      torch.ones(k, dtype=torch.long), alpha=alpha, gamma=0.0)
    sequential = 0.0
    for _ in range(k):
        sequential += alpha * (1.0 - sequential)
    assert Q[0, 0].item() == pytest.approx(sequential) == pytest.approx(1 - (1 - alpha) ** k)


def test_linear_q_on_one_hot_features_is_tabular_q_learning():
    mdp = make_mdp("chain")
    f = one_hot_features(mdp.num_states, mdp.num_actions)
    tab = td_control(make_env("chain", num_envs=1, seed=3), "qlearning", 200, alpha=0.5, gamma=0.9, seed=3)
    lin = td_control(make_env("chain", num_envs=1, seed=3), "linear_q", 200, alpha=0.5, gamma=0.9, features=f, seed=3)
    assert torch.allclose(tab["Q"], lin["Q"])
    assert tab["Q"][mdp.state_index("B"), mdp.action_index("right")].item() == pytest.approx(10.0, abs=1e-3)


def test_grid_features_are_the_coordinates_per_action():
    mdp = make_mdp("gridworld")
    f = grid_features(mdp.states, mdp.num_actions)
    s = mdp.state_index((2, 3))
    assert f.shape == (11, 4, 12)
    assert f[s, 1, 3:6].tolist() == pytest.approx([1.0, 0.5, 1.0]) and f[s, 1].sum() == pytest.approx(2.5)


@pytest.mark.slow
def test_truncation_bootstraps_from_the_true_last_state():
    """recycling is continuing: every episode ends by the time limit, so no transition is
    terminal and Q must approach the discounted value, not the one-step reward."""
    env = make_env("recycling", num_envs=64, seed=0, max_episode_steps=2)
    state = td_control(env, "qlearning", 200_000, alpha=1.0, alpha_schedule="visits", gamma=0.5,
                       explorer=Explorer(eps_start=0.5), seed=0)
    mdp = make_mdp("recycling")
    U, _ = value_iteration(mdp, 0.5)
    assert state["Q"].max(-1).values.tolist() == pytest.approx(U.tolist(), abs=0.05)


def test_bad_method_and_schedule():
    env = make_env("chain", num_envs=1)
    with pytest.raises(ValueError, match="method: expected one of qlearning, sarsa"):
        td_control(env, "montecarlo", 10)
    with pytest.raises(ValueError, match=r"alpha: expected a step size in \(0, 1\], got -0.5"):
        td_control(env, "qlearning", 10, alpha=-0.5)


def test_softmax_picks_each_action_with_the_decks_probability():
    """Bryan Pardo's *Reinforcement Learning*: p(A = a | S = s) = exp Q(s, a) / sum_a' exp Q(s, a'),
    in expected SARSA's target (``action_probabilities``) and in the actions drawn (``select_actions``)."""
    from deeprl.tabular import action_probabilities, select_actions

    Q = torch.tensor([[1.0, 2.0, 0.0, -1.0]], dtype=torch.float64)
    by_the_formula = Q.exp() / Q.exp().sum()
    assert torch.allclose(action_probabilities(Q, "softmax", temperature=1.0), by_the_formula)
    drawn = select_actions(Q.expand(200_000, -1), torch.zeros(200_000, 4), 1, "softmax", torch.Generator().manual_seed(0))
    frequencies = torch.bincount(drawn, minlength=4).double() / drawn.numel()
    assert (frequencies - by_the_formula[0]).abs().max() < 0.005  # 200,000 draws: a binomial's spread is ~0.001
    # a temperature divides Q: tau = 2 flattens it to exp(Q / 2)
    flat = (Q / 2).exp() / (Q / 2).exp().sum()
    assert torch.allclose(action_probabilities(Q, "softmax", temperature=2.0), flat)
