"""The small Pac-Man and approximate Q-learning with the decks' features (*Module 4*, 4.5;
*INFOB2KI*, "Approximate Q-Learning"): the maze's rules, the features and the weight update by hand,
pluggable feature sets, and a run that learns to clear the maze."""

import pytest
import torch
from conftest import read_summary, run_cli

from deeprl.config import ConfigError
from deeprl.envs import make_mdp
from deeprl.envs.pacman import pacman_features
from deeprl.tabular import feature_table, linear_q_update, register_features
from deeprl.tabular.features import FEATURES

START = ((1, 1), (3, 3), ((1, 2), (1, 3), (5, 3)))  # Pac-Man, the ghost, the food


def test_the_maze_s_rules():
    mdp = make_mdp("pacman")
    assert mdp.num_states == 794 and mdp.start[mdp.state_index(START)] == 1.0
    s, north = mdp.state_index(START), mdp.action_index("north")
    # north onto the food at (1, 2): -1 + 10; the ghost at (3, 3) moves east or west, one half each
    after = {mdp.states[int(t)]: (mdp.P[s, north, t].item(), mdp.R[s, north, t].item()) for t in mdp.P[s, north].nonzero()}
    food = ((1, 3), (5, 3))
    assert after == {((1, 2), (2, 3), food): (0.5, 9.0), ((1, 2), (4, 3), food): (0.5, 9.0)}
    # walking into the ghost loses: -1 - 500
    beside = mdp.state_index(((2, 3), (3, 3), ((1, 2), (1, 3), (5, 3))))
    lose = mdp.state_index("lose")
    assert mdp.P[beside, mdp.action_index("east"), lose] == 1.0 and mdp.R[beside, mdp.action_index("east"), lose] == -501.0
    # the last food wins: -1 + 10 + 500
    last = mdp.state_index(((4, 3), (1, 1), ((5, 3),)))
    win = mdp.state_index("win")
    assert mdp.P[last, mdp.action_index("east"), win] == 1.0 and mdp.R[last, mdp.action_index("east"), win] == 509.0


def test_the_decks_features_of_a_q_state_by_hand():
    """At the start, north: Pac-Man would be at (1, 2), 3 squares from the ghost by the maze (up to
    (1, 3), along to (3, 3)), on food; the maze is a ring of 12 cells, its longest distance 6."""
    mdp = make_mdp("pacman")
    f = pacman_features(mdp)[mdp.state_index(START), mdp.action_index("north")]
    assert f.tolist() == [1.0, 3 / 6, 0.0, 1.0, 1.0]  # bias, ghost distance, food distance, ghost within 3, eats
    east = pacman_features(mdp)[mdp.state_index(START), mdp.action_index("east")]
    # east, to (2, 1): 5 from the ghost (back by (1, 1), up the left side), 2 from the food at (1, 2)
    assert east.tolist() == pytest.approx([1.0, 5 / 6, 2 / 6, 0.0, 0.0])
    assert (pacman_features(mdp)[mdp.terminal] == 0).all()


def test_the_weight_update_blames_the_features_that_were_on():
    """w <- w + alpha [r + gamma max_a' Q(s', a') - Q(s, a)] f(s, a), by hand on two transitions."""
    features = torch.tensor([[[1.0, 0.5, 0.0]], [[1.0, 0.0, 1.0]], [[0.0, 0.0, 0.0]]], dtype=torch.float64)  # [3, 1, 3]
    w = torch.zeros(3, dtype=torch.float64)
    Q = features @ w
    delta = linear_q_update(w, features, Q, 0, 0, 9.0, 1, alpha=0.1, gamma=0.5)
    assert delta.tolist() == [9.0] and w.tolist() == pytest.approx([0.9, 0.45, 0.0])
    Q = features @ w  # Q(1) = 0.9, Q(0) = 0.9 + 0.225
    delta = linear_q_update(w, features, Q, 1, 0, -1.0, 0, alpha=0.1, gamma=0.5)
    assert delta.item() == pytest.approx(-1.0 + 0.5 * 1.125 - 0.9)
    assert w.tolist() == pytest.approx([0.9 + 0.1 * delta.item(), 0.45, 0.1 * delta.item()])
    # a terminal next state adds no future: the target is the reward alone
    before, q = w.clone(), (features[0, 0] @ w).item()
    delta = linear_q_update(w, features, features @ w, 0, 0, 2.0, 1, alpha=0.1, gamma=0.5, terminated=True)
    assert delta.item() == pytest.approx(2.0 - q)
    assert torch.allclose(w, before + 0.1 * (2.0 - q) * features[0, 0])


def test_feature_sets_are_pluggable_by_name():
    from deeprl.algos import algorithms
    from deeprl.train import resolve_config

    @register_features("test_distance_to_goal")
    def distance(mdp):
        f = torch.zeros(mdp.num_states, mdp.num_actions, 2, dtype=torch.float64)
        f[..., 0] = 1.0
        return f

    try:
        cfg = resolve_config(["algo=linear_q", "env=chain", "algo.features=test_distance_to_goal"])
        env, _ = algorithms()["linear_q"].make_envs(cfg)
        assert algorithms()["linear_q"](cfg, env).features.shape == (3, 2, 2)
        cfg = resolve_config(["algo=linear_q", "env=chain", "algo.features=nope"])
        with pytest.raises(ConfigError, match=r"^algo.features: expected one of grid, onehot, pacman, test_distance"):
            algorithms()["linear_q"](cfg, env)
        with pytest.raises(ConfigError, match="'pacman' reads a Pac-Man maze's states, got env=chain"):
            feature_table("pacman", make_mdp("chain"))
    finally:
        FEATURES.pop("test_distance_to_goal")


@pytest.mark.slow
def test_approximate_q_learning_with_the_decks_features_clears_the_maze(tmp_path):
    run_dir = tmp_path / "pacman"
    proc = run_cli("deeprl.train", "algo=linear_q", "env=pacman", f"hydra.run.dir={run_dir}")  # tuned: the features
    assert proc.returncode == 0, proc.stderr
    assert "weights w (pacman features): " in proc.stdout
    summary = read_summary(run_dir)
    assert sum(r > 0 for r in summary["eval_returns"]) >= 18  # a win scores +500 and more, a loss -500 and less
    bias, ghost, food, near_ghost, eats = summary["weights"]
    # the signs of Module 4's weights: away from the ghost is good (+2), far from food bad (-1), a ghost near bad (-3)
    assert ghost > 0 and food < 0 and near_ghost < 0 and eats > 0
