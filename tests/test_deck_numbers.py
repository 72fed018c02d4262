"""The decks' numbers that the command line prints, each checked fast through the code path a learner
runs (deeprl.learn: the CLI's composition, the algorithm's own loop, its printed lines and summary.json),
beside the slow tests that run the CLI itself end to end."""

import pytest
import torch

import deeprl
from deeprl.envs import make_env, make_mdp
from deeprl.tabular import Explorer, td_control


def test_policy_enumeration_prints_the_three_policies_3_12_and_minus_988(tmp_path, capsys):
    """Bryan Pardo's deck: the three policies of its MDP score 3, 12 and -988; policy 2 is best."""
    summary = deeprl.learn("policy_enumeration", "three_policies", run_dir=tmp_path / "run", overrides=["logger=none"])
    assert ("  policy 1: 0 -> 1 -> 3 -> 5  mean return 3.00\n  policy 2: 0 -> 1 -> 4 -> 5  mean return 12.00  <- best\n"
            "  policy 3: 0 -> 2 -> 4 -> 5  mean return -988.00\n") in capsys.readouterr().out
    assert [p["score"] for p in summary["policies"]] == [3.0, 12.0, -988.0] and summary["best_policy"] == 2


def test_epsilon_greedy_beats_greedy_on_the_ten_armed_testbed(tmp_path):
    """Bryan Pardo's deck (after Sutton & Barto fig. 2.2): epsilon = 0.1 earns more and finds the best arm
    more often than greedy, which settles on the first arm that paid."""
    runs = {selection: deeprl.learn("bandit", "bandit10", run_dir=tmp_path / selection,
                                    overrides=[f"algo.selection={selection}", "algo.runs=1000", "algo.steps=500", "logger=none"])
            for selection in ("greedy", "epsilon_greedy")}
    greedy, eps = runs["greedy"], runs["epsilon_greedy"]
    assert eps["avg_reward_last"] > greedy["avg_reward_last"] + 0.1
    assert greedy["optimal_action_last"] < 0.45 < 0.65 < eps["optimal_action_last"]


class _AlwaysRight(Explorer):
    def act(self, Q_rows, N_rows, frames, episode, gen, allowed_rows=None):
        return torch.ones(Q_rows.shape[0], dtype=torch.long)  # the chain's "right"


def test_q_learning_along_env_chain_gives_the_decks_5_then_2_25_and_7_5():
    """*Module 4*: A -> B -> C (+10), gamma 0.9, alpha 0.5, right every time: Q(B, right) = 5.0 after the
    first episode (Q(A, right) still 0); 2.25 and 7.5 after the second. On env=chain, by td_control."""
    assert make_mdp("chain").actions == ("left", "right") and make_mdp("chain").states == ("A", "B", "C")
    env = make_env("chain", num_envs=1, seed=0)
    state = td_control(env, "qlearning", 2, alpha=0.5, gamma=0.9, explorer=_AlwaysRight(), seed=0)
    A, B, RIGHT = 0, 1, 1
    assert (state["Q"][A, RIGHT].item(), state["Q"][B, RIGHT].item(), state["episodes"]) == (0.0, 5.0, 1)
    td_control(env, "qlearning", 4, alpha=0.5, gamma=0.9, explorer=_AlwaysRight(), seed=0, state=state)
    assert state["Q"][A, RIGHT].item() == pytest.approx(2.25) and state["Q"][B, RIGHT].item() == pytest.approx(7.5)


def test_approximate_q_learning_on_pacman_takes_the_decks_weight_signs(tmp_path, capsys):
    """*Module 4*'s weights: away from the ghost good (+2), far from food bad (-1), a ghost near bad (-3).
    A fifth of the tuned budget (20,000 frames) already gives them, on seeds 0-2."""
    summary = deeprl.learn("linear_q", "pacman", run_dir=tmp_path / "run", overrides=["logger=none", "total_frames=20000"])
    assert "weights w (pacman features): " in capsys.readouterr().out
    bias, ghost, food, near_ghost, eats = summary["weights"]
    assert ghost > 0 and food < 0 and near_ghost < 0 and eats > 0
