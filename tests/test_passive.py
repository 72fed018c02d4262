"""Passive RL worked examples of the decks: direct evaluation, ADP's counts, TD-learning."""

import pytest
import torch

from deeprl.envs import make_mdp
from deeprl.envs.course import five_state
from deeprl.tabular.passive import (
    ModelEstimate,
    adaptive_dynamic_programming,
    direct_utility_estimation,
    episodes_to_tensors,
)
from deeprl.tabular.td import td0_update

# INFOB2KI, slide 18: the four observed episodes under the policy B east, C east, E north, exits
EPISODES = [
    [("B", "east", -1, "C"), ("C", "east", -1, "D"), ("D", "exit", 10, "x")],
    [("B", "east", -1, "C"), ("C", "east", -1, "D"), ("D", "exit", 10, "x")],
    [("E", "north", -1, "C"), ("C", "east", -1, "A"), ("A", "exit", -10, "x")],
    [("E", "north", -1, "C"), ("C", "east", -1, "D"), ("D", "exit", 10, "x")],
]


@pytest.mark.parametrize("first_visit", [False, True])
def test_direct_evaluation_example(first_visit):
    """A = -10, B = +8, C = +4, D = +10, E = -2 (gamma = 1)."""
    mdp = five_state()
    t = episodes_to_tensors(mdp, EPISODES)
    U, samples = direct_utility_estimation(t["states"], t["rewards"], t["ends"], mdp.num_states, 1.0, first_visit, t["valid"])
    got = {s: U[mdp.state_index(s)].item() for s in "ABCDE"}
    assert got == {"A": -10.0, "B": 8.0, "C": 4.0, "D": 10.0, "E": -2.0}
    assert samples[mdp.state_index("C")] == 4 and torch.isnan(U[mdp.state_index("x")])


def test_first_and_every_visit_differ_on_a_revisit():
    mdp = five_state()
    # B -> B (bumped west), B -> C -> D -> exit: every-visit B samples 7 and 8; first-visit only 7
    t = episodes_to_tensors(mdp, [[("B", "west", -1, "B"), ("B", "east", -1, "C"), ("C", "east", -1, "D"), ("D", "exit", 10, "x")]])
    B = mdp.state_index("B")
    every, _ = direct_utility_estimation(t["states"], t["rewards"], t["ends"], mdp.num_states, 1.0, False, t["valid"])
    first, _ = direct_utility_estimation(t["states"], t["rewards"], t["ends"], mdp.num_states, 1.0, True, t["valid"])
    assert every[B].item() == 7.5 and first[B].item() == 7.0


def test_due_gridworld_samples():
    """*Module 4*, 4.3: (1,1) -> (1,2) -> (1,3) -> (2,3) -> (3,3) -> (4,3): samples +0.80 and +0.84."""
    mdp = make_mdp("gridworld")
    path = [(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (4, 3)]
    moves = ["up", "up", "right", "right", "right", "up"]
    episode = [(s, a, -0.04, s2) for s, a, s2 in zip(path, moves, path[1:])] + [((4, 3), "up", 1.0, (4, 3))]
    t = episodes_to_tensors(mdp, [episode])
    U, _ = direct_utility_estimation(t["states"], t["rewards"], t["ends"], mdp.num_states, 1.0)
    assert U[mdp.state_index((1, 1))].item() == pytest.approx(0.80)
    assert U[mdp.state_index((1, 2))].item() == pytest.approx(0.84)


def test_adp_count_estimate_78_of_100():
    """From (3,1), Up 100 times: 78 to (3,2), 12 to (2,1), 10 to (4,1) -> P = 0.78, 0.12, 0.10."""
    mdp = make_mdp("gridworld")
    model = ModelEstimate(mdp.num_states, mdp.num_actions)
    s, up = mdp.state_index((3, 1)), mdp.action_index("up")
    landed = [mdp.state_index((3, 2))] * 78 + [mdp.state_index((2, 1))] * 12 + [mdp.state_index((4, 1))] * 10
    model.update(torch.full((100,), s), torch.full((100,), up), torch.full((100,), -0.04), torch.tensor(landed))
    P = model.transition_estimate()[s, up]
    assert P[mdp.state_index((3, 2))].item() == pytest.approx(0.78)
    assert P[mdp.state_index((2, 1))].item() == pytest.approx(0.12)
    assert P[mdp.state_index((4, 1))].item() == pytest.approx(0.10)


def test_adp_uses_the_structure_direct_evaluation_ignores():
    """From the same four episodes ADP gives B = E = 3: both lead to C (the deck's question)."""
    mdp = five_state()
    t = episodes_to_tensors(mdp, EPISODES)
    v = t["valid"]
    model = ModelEstimate(mdp.num_states, mdp.num_actions)
    model.update(t["states"][v], t["actions"][v], t["rewards"][v], t["next_states"][v], t["terminated"][v])
    policy = torch.tensor([mdp.action_index(a) for a in ("exit", "east", "east", "exit", "north", "exit")])
    U = adaptive_dynamic_programming(model, policy, 1.0, mdp.states, mdp.actions)
    assert U[[mdp.state_index(s) for s in "ABCDE"]].tolist() == pytest.approx([-10, 3, 4, 10, 3])


def test_td_learning_example():
    """INFOB2KI, slides 22-24, on the deck's own MDP: -2 a move (``env.step_reward=-2``; the direct-
    evaluation example's -1 is the env's default), gamma = 1, alpha = 1/2, V(D) = 8 initially.
    B, east, -2, C: V(B) <- -1.  C, east, -2, D: V(C) <- 3."""
    mdp = make_mdp("five_state", step_reward=-2.0)
    V = torch.zeros(mdp.num_states, dtype=torch.float64)
    V[mdp.state_index("D")] = 8.0
    B, C, D = (mdp.state_index(s) for s in "BCD")
    east = mdp.action_index("east")
    # the experience tuples, read off the env: B east lands in C, C east in D (or slips to A)
    assert mdp.P[B, east, C] == 1.0 and mdp.P[C, east, D] == 0.75
    r_bc, r_cd = mdp.R[B, east, C].item(), mdp.R[C, east, D].item()
    assert (r_bc, r_cd) == (-2.0, -2.0)
    td0_update(V, B, r_bc, C, alpha=0.5, gamma=1.0)
    assert V[B].item() == -1.0
    td0_update(V, C, r_cd, D, alpha=0.5, gamma=1.0)
    assert (V[B].item(), V[C].item(), V[D].item()) == (-1.0, 3.0, 8.0)
