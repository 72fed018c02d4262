"""Planning on the course's 4x3 gridworld, at the decks' printed precision."""

import pytest
import torch

from deeprl.envs.course import grid_layout, gridworld_4x3
from deeprl.envs.mdp import tabular_mdp
from deeprl.tabular import (
    policy_evaluation,
    policy_evaluation_iterative,
    policy_iteration,
    value_iteration,
)

# The deck's value-iteration example: noise 0.2, gamma 0.9, living reward 0.
DECK = dict(living_reward=0.0, noise=0.2)
CONVERGED = {  # "Converged (V*)", top row first
    (1, 3): 0.64, (2, 3): 0.74, (3, 3): 0.85, (4, 3): 1.0,
    (1, 2): 0.57, (3, 2): 0.57, (4, 2): -1.0,
    (1, 1): 0.49, (2, 1): 0.43, (3, 1): 0.48, (4, 1): 0.28,
}
# The optimal policy: route around the -1, and the cell below it points away from it.
OPTIMAL = {
    (1, 3): "right", (2, 3): "right", (3, 3): "right",
    (1, 2): "up", (3, 2): "up",
    (1, 1): "up", (2, 1): "left", (3, 1): "up", (4, 1): "left",
}


def test_gridworld_layout_and_names():
    mdp = gridworld_4x3()
    assert mdp.num_states == 11 and mdp.actions == ("up", "down", "left", "right")
    assert mdp.start[mdp.state_index((1, 1))] == 1.0
    assert mdp.terminal.sum() == 2 and mdp.terminal[mdp.state_index((4, 3))]
    with pytest.raises(KeyError, match=r"unknown state \(2, 2\)"):
        mdp.state_index((2, 2))  # the wall
    with pytest.raises(KeyError, match="unknown action 'jump'"):
        mdp.action_index("jump")
    # Up from (1,1): 0.8 to (1,2), 0.1 left into the edge (stay), 0.1 right to (2,1)
    row = mdp.P[mdp.state_index((1, 1)), mdp.action_index("up")]
    assert row[mdp.state_index((1, 2))] == pytest.approx(0.8)
    assert row[mdp.state_index((1, 1))] == pytest.approx(0.1)
    assert row[mdp.state_index((2, 1))] == pytest.approx(0.1)


def test_bellman_backup_for_up_at_3_1():
    """Q(Up) at (3,1) = R(3,1) + gamma [0.8 U(3,2) + 0.1 U(2,1) + 0.1 U(4,1)] (*Module 4*, 4.2)."""
    mdp = gridworld_4x3(living_reward=-0.04)
    U = torch.rand(mdp.num_states, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    u = lambda cell: U[mdp.state_index(cell)].item()  # noqa: E731
    q = mdp.q_backup(U, 0.9)[mdp.state_index((3, 1)), mdp.action_index("up")].item()
    assert q == pytest.approx(-0.04 + 0.9 * (0.8 * u((3, 2)) + 0.1 * u((2, 1)) + 0.1 * u((4, 1))))


def test_bellman_backup_at_3_1_on_the_grids_own_numbers():
    """*Module 4*'s worked backup, with the converged utilities (gamma 0.9, R = -0.04, noise 0.2):
    Q(Up) = -0.04 + 0.9 [0.8 U(3,2) + 0.1 U(2,1) + 0.1 U(4,1)] = -0.04 + 0.9 [0.8 (0.486) + 0.1 (0.254)
    + 0.1 (0.130)] = 0.345, which is U(3,1): Up is the best action there. The deck's second line puts
    U(4,1) = -1 ("slips right -> terminal!"), but its own grid has (4,1) as an ordinary cell and the -1
    terminal at (4,2); with -1 there the line would give 0.243. Pinned here: the grid's numbers."""
    mdp = gridworld_4x3(living_reward=-0.04)
    U, policy = value_iteration(mdp, gamma=0.9, tol=1e-12)
    u = lambda cell: U[mdp.state_index(cell)].item()  # noqa: E731
    assert [round(u(c), 3) for c in ((3, 2), (2, 1), (4, 1))] == [0.486, 0.254, 0.130]
    assert not mdp.terminal[mdp.state_index((4, 1))] and mdp.R[mdp.state_index((4, 2))].item() == -1.0
    q = mdp.q_backup(U, 0.9)[mdp.state_index((3, 1))]
    assert round(q[mdp.action_index("up")].item(), 3) == 0.345 == round(u((3, 1)), 3)
    assert mdp.actions[policy[mdp.state_index((3, 1))]] == "up"
    with_the_decks_minus_1 = -0.04 + 0.9 * (0.8 * u((3, 2)) + 0.1 * u((2, 1)) + 0.1 * -1.0)
    assert round(with_the_decks_minus_1, 3) == 0.243


def test_value_iteration_first_sweep_is_0_72():
    mdp = gridworld_4x3(**DECK)
    U, _ = value_iteration(mdp, gamma=0.9, sweeps=1)
    assert U[mdp.state_index((3, 3))].item() == pytest.approx(0.72)
    others = [c for c in mdp.states if c not in ((3, 3), (4, 3), (4, 2))]
    assert all(U[mdp.state_index(c)].item() == 0 for c in others)


def test_value_iteration_converges_to_the_decks_values_and_policy():
    mdp = gridworld_4x3(**DECK)
    U, policy = value_iteration(mdp, gamma=0.9, tol=1e-12)
    for cell, value in CONVERGED.items():
        assert round(U[mdp.state_index(cell)].item(), 2) == value, cell
    for cell, action in OPTIMAL.items():
        assert mdp.actions[policy[mdp.state_index(cell)]] == action, cell
    table = grid_layout(mdp, U)
    assert table.splitlines()[1].split() == ["0.57", "####", "0.57", "-1.00"]


def test_policy_iteration_agrees_with_value_iteration():
    for living in (0.0, -0.04):
        mdp = gridworld_4x3(living_reward=living)
        U_vi, pi_vi = value_iteration(mdp, gamma=0.9, tol=1e-13)
        U_pi, pi_pi = policy_iteration(mdp, gamma=0.9)
        assert torch.allclose(U_vi, U_pi, atol=1e-9)
        nonterminal = ~mdp.terminal
        assert torch.equal(pi_vi[nonterminal], pi_pi[nonterminal])


def test_exact_and_iterative_policy_evaluation_agree():
    mdp = gridworld_4x3(living_reward=-0.04)
    _, policy = value_iteration(mdp, gamma=1.0, tol=1e-12)
    exact = policy_evaluation(mdp, policy, gamma=1.0)
    iterative = policy_evaluation_iterative(mdp, policy, gamma=1.0, tol=1e-13)
    assert torch.allclose(exact, iterative, atol=1e-8)
    # Russell & Norvig's 4x3 utilities with R = -0.04, gamma = 1: U(1,1) = 0.705, U(3,3) = 0.918
    assert exact[mdp.state_index((1, 1))].item() == pytest.approx(0.705, abs=5e-4)
    assert exact[mdp.state_index((3, 3))].item() == pytest.approx(0.918, abs=5e-4)


def test_transition_reward_convention():
    """R(s, a, s') on the transition: A -go-> B -go-> C(terminal) paying +10 on arrival at C."""
    P = torch.zeros(3, 1, 3)
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
    R = torch.zeros(3, 1, 3)
    R[1, 0, 2] = 10.0
    mdp = tabular_mdp("ABC", ["go"], P, R, terminal=[False, False, True], reward_convention="transition")
    U, _ = value_iteration(mdp, gamma=0.9)
    assert U.tolist() == pytest.approx([9.0, 10.0, 0.0])
    assert policy_evaluation(mdp, torch.zeros(3, dtype=torch.long), 0.9).tolist() == pytest.approx([9.0, 10.0, 0.0])


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda P, R: P.__setitem__((0, 0, 1), 0.5), r"transition row P\['A', 'go', :\] sums to 0.5, expected 1"),
        (lambda P, R: P.__setitem__((0, 0, 1), -1.0), "is negative"),
    ],
)
def test_bad_transition_tables_are_refused(change, message):
    P = torch.zeros(3, 1, 3)
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
    R = torch.zeros(3)
    change(P, R)
    with pytest.raises(ValueError, match=message):
        tabular_mdp("ABC", ["go"], P, R, terminal=[False, False, True])


def test_discount_outside_0_1_is_refused():
    with pytest.raises(ValueError, match=r"gamma: expected a discount in \[0, 1\], got 1.5"):
        value_iteration(gridworld_4x3(), gamma=1.5)
    with pytest.raises(ValueError, match=r"noise: expected a probability in \[0, 1\], got 2"):
        gridworld_4x3(noise=2)


def test_utility_heatmap_writes_each_number_in_the_ink_that_reads_on_its_cell():
    from deeprl.tabular import value_iteration
    from deeprl.tabular.report import ink_on, value_figure

    mdp = gridworld_4x3()
    U, policy = value_iteration(mdp, gamma=1.0)[:2]
    fig = value_figure(mdp, U, policy)
    ink = {text.get_text(): text.get_color() for text in fig.axes[0].texts}
    assert ink["-1.00"] == "white"  # the deep-red exit
    assert ink["1.00"] == "white"  # the deep-green exit
    assert {ink[f"{u:.2f}"] for u in U.tolist() if -0.5 < u < 0.5} == {"black"}  # pale middle cells
    assert ink_on((1.0, 1.0, 0.75, 1.0)) == "black" and ink_on((0.65, 0.0, 0.15, 1.0)) == "white"
