"""The decks' TD and Q-learning worked examples, at their printed precision."""

import pytest
import torch

from deeprl.tabular import (
    expected_sarsa_update,
    q_learning_update,
    sarsa_update,
    td0_update,
)


def test_td_update_gridworld_example():
    """U(3,1)=0.5, U(3,2)=0.7, R=-0.04, gamma=0.9, alpha=0.1: target 0.59, delta 0.09, U <- 0.509."""
    U = torch.tensor([0.5, 0.7], dtype=torch.float64)  # 0: (3,1), 1: (3,2)
    delta = td0_update(U, 0, -0.04, 1, alpha=0.1, gamma=0.9)
    assert delta.item() == pytest.approx(0.09)
    assert round(U[0].item(), 3) == 0.509 and U[1].item() == 0.7


def test_td_update_self_check():
    """U(s)=2.0, R=1, U(s')=3.0, gamma=0.9, alpha=0.1 -> target 3.7, error 1.7, U <- 2.17."""
    U = torch.tensor([2.0, 3.0], dtype=torch.float64)
    delta = td0_update(U, 0, 1.0, 1, alpha=0.1, gamma=0.9)
    assert delta.item() + 2.0 == pytest.approx(3.7) and delta.item() == pytest.approx(1.7)
    assert U[0].item() == pytest.approx(2.17)


def test_q_learning_chain_example():
    """A -> B -> C (+10), gamma 0.9, alpha 0.5: Q(B,R)=5.0 after episode 1; 2.25 and 7.5 after 2."""
    A, B, C, RIGHT = 0, 1, 2, 0
    Q = torch.zeros(3, 1, dtype=torch.float64)
    for _ in range(2):
        q_learning_update(Q, A, RIGHT, 0.0, B, alpha=0.5, gamma=0.9)
        q_learning_update(Q, B, RIGHT, 10.0, C, alpha=0.5, gamma=0.9, terminated=True)
        if _ == 0:
            assert (Q[A, RIGHT].item(), Q[B, RIGHT].item()) == (0.0, 5.0)
    assert Q[A, RIGHT].item() == pytest.approx(2.25) and Q[B, RIGHT].item() == pytest.approx(7.5)


def test_termination_stops_bootstrapping_truncation_does_not():
    Q = torch.tensor([[0.0], [4.0]], dtype=torch.float64)
    terminated = q_learning_update(Q.clone(), 0, 0, 1.0, 1, alpha=1.0, gamma=0.5, terminated=True)
    truncated = q_learning_update(Q.clone(), 0, 0, 1.0, 1, alpha=1.0, gamma=0.5, terminated=False)
    assert terminated.item() == 1.0 and truncated.item() == 1.0 + 0.5 * 4.0


def test_sarsa_and_expected_sarsa_targets():
    Q = torch.tensor([[0.0, 0.0], [2.0, 6.0]], dtype=torch.float64)
    assert sarsa_update(Q.clone(), 0, 0, 1.0, 1, 0, alpha=1.0, gamma=0.5).item() == pytest.approx(1.0 + 0.5 * 2.0)
    probs = torch.tensor([[0.25, 0.75]])
    got = expected_sarsa_update(Q.clone(), 0, 0, 1.0, 1, probs, alpha=1.0, gamma=0.5).item()
    assert got == pytest.approx(1.0 + 0.5 * (0.25 * 2.0 + 0.75 * 6.0))


def test_batched_updates_touch_each_transition():
    U = torch.zeros(4, dtype=torch.float64)
    td0_update(U, torch.tensor([0, 1, 2]), torch.tensor([1.0, 2.0, 3.0]), torch.tensor([3, 3, 3]), alpha=0.5, gamma=1.0)
    assert U.tolist() == [0.5, 1.0, 1.5, 0.0]


def test_bad_step_size_and_discount():
    with pytest.raises(ValueError, match=r"alpha: expected a step size in \(0, 1\], got -0.1"):
        td0_update(torch.zeros(2), 0, 0.0, 1, alpha=-0.1, gamma=0.9)
    with pytest.raises(ValueError, match=r"gamma: expected a discount in \[0, 1\], got 2"):
        q_learning_update(torch.zeros(2, 2), 0, 0, 0.0, 1, alpha=0.1, gamma=2)


def test_q_update_from_72_to_90():
    """INFOB2KI, slide 32: gamma = 0.9, alpha = 1, Q(s1, right) = 72; from s2 the actions are worth
    63, 81 and 100, so the sample is 0 + 0.9 max{63, 81, 100} = 90 and Q(s1, right) becomes 90."""
    S1, S2, RIGHT = 0, 1, 0
    Q = torch.tensor([[72.0, 0.0, 0.0], [63.0, 81.0, 100.0]], dtype=torch.float64)
    delta = q_learning_update(Q, S1, RIGHT, 0.0, S2, alpha=1.0, gamma=0.9)
    assert delta.item() == pytest.approx(18.0) and Q[S1, RIGHT].item() == pytest.approx(90.0)
    assert Q[S2].tolist() == [63.0, 81.0, 100.0]


def _move(mdp, s: str, a: str) -> tuple[int, int, float, int, bool]:
    """The experience tuple (s, a, r, s', terminated) of a deterministic move, read off the env's P and R."""
    si, ai = mdp.state_index(s), mdp.action_index(a)
    to = int(mdp.P[si, ai].argmax())
    assert mdp.P[si, ai, to] == 1.0
    return si, ai, mdp.R[si, ai, to].item(), to, bool(mdp.terminal[to])


def test_the_reward_spreads_back_through_the_grid_one_episode_at_a_time():
    """Bryan Pardo's *Reinforcement Learning*: Q(D, East) = alpha 100 after the first episode,
    Q(C, North) = alpha^2 gamma 100 after the second, Q(A, East) = alpha^3 gamma^2 100 after the third."""
    from deeprl.envs import make_mdp

    mdp, alpha, gamma = make_mdp("goal_grid"), 0.5, 0.9
    Q = torch.zeros(mdp.num_states, mdp.num_actions, dtype=torch.float64)
    q = lambda s, a: Q[mdp.state_index(s), mdp.action_index(a)].item()  # noqa: E731
    episodes = [[("D", "east")], [("C", "north"), ("D", "east")], [("A", "east"), ("C", "north"), ("D", "east")]]
    seen = []
    for episode in episodes:
        for s, a in episode:
            si, ai, r, to, terminated = _move(mdp, s, a)
            q_learning_update(Q, si, ai, r, to, alpha=alpha, gamma=gamma, terminated=terminated)
            seen.append((s, a, mdp.states[to], r))
        if len(seen) == 1:
            assert q("D", "east") == pytest.approx(alpha * 100)
        if len(seen) == 2:  # C -> D was updated before D -> G moved again
            assert q("C", "north") == pytest.approx(alpha**2 * gamma * 100)
        if len(seen) == 4:
            assert q("A", "east") == pytest.approx(alpha**3 * gamma**2 * 100)
    assert seen[0] == ("D", "east", "G", 100.0) and seen[1] == ("C", "north", "D", 0.0)


# The grid's asymptotic Q values, gamma = 0.9 (north, south, east, west; off the grid: stay put).
GOAL_GRID_Q = {
    "A": (81.0, 72.9, 81.0, 72.9), "C": (90.0, 81.0, 90.0, 72.9), "E": (100.0, 90.0, 90.0, 81.0),
    "B": (81.0, 72.9, 90.0, 81.0), "D": (90.0, 81.0, 100.0, 81.0),
}


def test_q_learning_reaches_the_grids_asymptotic_q_values():
    """The deck's last picture: Q-learning from a random behaviour policy (off-policy) converges to the
    table above, value iteration's Q*; 100 next to the goal, and a factor gamma a step further away."""
    from deeprl.envs import make_env
    from deeprl.tabular import Explorer, td_control, value_iteration

    env = make_env("goal_grid", num_envs=64, seed=0)
    mdp = env.base_env.mdp
    U, _ = value_iteration(mdp, 0.9)
    Q_star = mdp.q_backup(U, 0.9)
    for s, row in GOAL_GRID_Q.items():
        assert Q_star[mdp.state_index(s)].tolist() == pytest.approx(list(row))
    state = td_control(env, "qlearning", total_frames=20_000, alpha=1.0, gamma=0.9, seed=0,
                       explorer=Explorer("epsilon_greedy", "constant", eps_start=1.0))
    live = ~mdp.terminal
    assert torch.allclose(state["Q"][live], Q_star[live], atol=1e-9)


@pytest.mark.slow
def test_q_learning_reaches_the_decks_converged_gridworld_with_the_deck_config(tmp_path):
    """CSE 478 Robot Autonomy's converged grid (living reward 0, noise 0.2, gamma 0.9) and its policy, by
    Q-learning from the command line the course page shows (configs/deck/qlearning-gridworld.yaml: why
    the default ends short of it, and the seeds it was chosen and checked on)."""
    from conftest import read_summary, run_cli

    deck = {(1, 3): 0.64, (2, 3): 0.74, (3, 3): 0.85, (1, 2): 0.57, (3, 2): 0.57,
            (1, 1): 0.49, (2, 1): 0.43, (3, 1): 0.48, (4, 1): 0.28}
    run = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=qlearning", "env=gridworld", "+deck=qlearning-gridworld", "seed=3",
                   f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    assert "greedy policy: optimal in 100% of states; return gap to value iteration 0.0" in proc.stdout
    summary = read_summary(run)
    assert summary["policy"] == {"(1, 3)": "right", "(2, 3)": "right", "(3, 3)": "right", "(1, 2)": "up", "(3, 2)": "up",
                                 "(1, 1)": "up", "(2, 1)": "left", "(3, 1)": "up", "(4, 1)": "left"}
    gaps = {cell: abs(summary["utilities"][str(cell)] - value) for cell, value in deck.items()}
    assert max(gaps.values()) < 0.01, gaps  # within a hundredth of each printed value
