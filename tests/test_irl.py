"""Maximum-entropy inverse RL (*Module 4*, 4.7): the soft backup, the visitation counts, the gradient
by hand, and from the CLI a reward recovered from a noisy expert that, planned on, beats it."""

import pytest
import torch
from conftest import read_summary, run_cli, scalars

from deeprl.algos.irl import demonstrated_visits, expected_visits, soft_policy
from deeprl.envs import make_mdp


def test_the_soft_policy_is_the_softmax_of_the_soft_q_values():
    """On the chain (A -> B -> C, C terminal; left from A stays at A) with R(C) = 1 and nothing
    elsewhere, gamma 0.5: V(C) = 1, Q(B, right) = 0.5, Q(B, left) = 0.5 V(A), Q(A, left) = 0.5 V(A),
    Q(A, right) = 0.5 V(B); pi(a | s) = exp(Q(s, a) - V(s)) with V = log sum_a exp Q."""
    mdp = make_mdp("chain")
    reward = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    pi = soft_policy(mdp, reward, 0.5, tol=1e-14)
    A, B = mdp.state_index("A"), mdp.state_index("B")
    left, right = mdp.action_index("left"), mdp.action_index("right")
    # the fixed point of V(A) = log(exp(0.5 V(A)) + exp(0.5 V(B))), V(B) = log(exp(0.5 V(A)) + exp(0.5))
    VA, VB = torch.tensor(0.0, dtype=torch.float64), torch.tensor(0.0, dtype=torch.float64)
    for _ in range(200):
        VA, VB = torch.logaddexp(0.5 * VA, 0.5 * VB), torch.logaddexp(0.5 * VA, torch.tensor(0.5, dtype=torch.float64))
    assert pi[B, right].item() == pytest.approx(torch.exp(0.5 - VB).item())
    assert pi[B, left].item() == pytest.approx(torch.exp(0.5 * VA - VB).item())
    assert pi[A, left].item() == pytest.approx(torch.exp(0.5 * VA - VA).item())
    assert pi[A, right].item() == pytest.approx(torch.exp(0.5 * VB - VA).item())
    # staying at A (left) keeps the soft value's entropy coming: with no reward yet, it is preferred
    assert pi[A, left] > pi[A, right]


def test_visits_are_counted_alike_from_the_model_and_from_the_demonstrations():
    """The chain under 'always right' from A: A at t = 0, B at t = 1, C entered at t = 2; discounted
    by gamma^t in both counts. Two demonstrated episodes of that policy give the same f~."""
    mdp = make_mdp("chain")
    right = torch.zeros(3, 2, dtype=torch.float64)
    right[:, mdp.action_index("right")] = 1.0
    g = 0.9
    assert expected_visits(mdp, right, horizon=10, gamma=g).tolist() == pytest.approx([1.0, g, g**2])
    A, B, C = 0, 1, 2
    states, next_states, episodes = torch.tensor([A, B, A, B]), torch.tensor([B, C, B, C]), torch.tensor([0, 0, 1, 1])
    assert demonstrated_visits(states, next_states, episodes, mdp.terminal, 3, g).tolist() == pytest.approx([1.0, g, g**2])
    # the gridworld's exit step starts from the terminal cell: it is counted once, as a step's state
    grid = make_mdp("gridworld")
    exit_cell = grid.state_index((4, 3))
    f = demonstrated_visits(torch.tensor([grid.state_index((3, 3)), exit_cell]), torch.tensor([exit_cell, exit_cell]),
                            torch.tensor([0, 0]), grid.terminal, grid.num_states, 1.0)
    assert f[exit_cell].item() == 1.0 and f.sum().item() == 2.0


def test_the_gradient_raises_the_reward_where_the_expert_goes_more_than_the_model():
    """From theta = 0 (uniform soft policy) the gradient f~ - D is positive on the expert's route
    through the gridworld and negative on the cells it avoids."""
    from deeprl.algos.experts import record
    from deeprl.envs import make_env
    from deeprl.tabular import value_iteration
    from deeprl.tabular.runs import table_policy

    mdp = make_mdp("gridworld", noise=0.0)
    env = make_env("gridworld", num_envs=4, seed=0, noise=0.0)
    demonstrations = record(env, table_policy(value_iteration(mdp, 0.9)[1]), 100)
    f = demonstrated_visits(demonstrations["state"], demonstrations["next", "state"], demonstrations["episode"],
                            mdp.terminal, mdp.num_states, 0.9)
    gap = f - expected_visits(mdp, soft_policy(mdp, torch.zeros(mdp.num_states, dtype=torch.float64), 0.9), 100, 0.9)
    cell = mdp.state_index
    assert gap[cell((4, 3))] > 0 and gap[cell((3, 3))] > 0  # the expert's goal, and the cell before it
    assert gap[cell((4, 2))] < 0 and gap[cell((4, 1))] < 0  # the -1 exit and the corner it never visits


@pytest.mark.slow
def test_the_reward_recovered_from_a_noisy_expert_planned_on_beats_the_expert(tmp_path):
    """Demonstrations with a random action at 40% of the steps: their expert scores far below the
    optimum by the true reward; the plan on the learned reward scores near the optimum."""
    clean, noisy = tmp_path / "clean", tmp_path / "noisy"
    for run_dir, noise in ((clean, 0.0), (noisy, 0.4)):
        proc = run_cli("deeprl.train", "algo=maxent_irl", "env=gridworld", f"algo.expert_noise={noise}",
                       f"hydra.run.dir={run_dir}")
        assert proc.returncode == 0, proc.stderr
        assert "expected return by the true reward: the expert's" in proc.stdout
    clean, noisy = read_summary(clean), read_summary(noisy)
    optimum = clean["expert_return"]  # the noise-free expert is value iteration's policy
    assert noisy["expert_return"] < optimum - 0.3
    # the plan wins back at least 90% of what the noise cost the expert
    assert noisy["plan_return"] - noisy["expert_return"] > 0.9 * (optimum - noisy["expert_return"])
    assert clean["plan_return"] > optimum - 0.05 and clean["return_gap"] < 0.02
    assert noisy["learned_reward"]["(4, 3)"] == max(noisy["learned_reward"].values())  # the +1 exit
    tags = scalars(tmp_path / "noisy")
    likelihood = [v for _, v in tags["irl/demo_log_likelihood"]]
    assert likelihood[-1] > likelihood[0] and tags["irl/visitation_gap"][-1][1] < tags["irl/visitation_gap"][0][1]
    assert (tmp_path / "noisy" / "demonstrations" / "meta.json").is_file()
    # resumed with more iterations, it goes on from its theta on the same demonstrations
    proc = run_cli("deeprl.train", f"resume={tmp_path / 'noisy'}", "algo.iterations=260")
    assert proc.returncode == 0, proc.stderr
    resumed = read_summary(tmp_path / "noisy")
    assert resumed["demonstrated_steps"] == noisy["demonstrated_steps"] and resumed["expert_return"] == noisy["expert_return"]
    steps = [step for step, _ in scalars(tmp_path / "noisy")["irl/visitation_gap"]]
    assert steps[-1] == 260 and 201 in steps
