"""Policy search (Bryan Pardo's *Reinforcement Learning*, "Learning Policies Directly"): the deck's
three policies, the hill-climbing rule by hand, and both from the CLI."""

import pytest
import torch
from conftest import read_summary, run_cli, scalars

from deeprl.algos.hill_climbing import LinearLogits, hill_climbing_step, make_policies, perturbations, sign_averages
from deeprl.algos.policy_enumeration import distinct_policies
from deeprl.algos.policy_search import scores
from deeprl.envs import make_env, make_mdp
from deeprl.tabular import policy_evaluation, value_iteration


def _as_table(mdp, policy):
    actions = torch.zeros(mdp.num_states, dtype=torch.long)
    for s, a in policy.items():
        actions[s] = a
    return actions


def test_the_three_policy_mdp_has_the_decks_three_policies_scoring_3_12_and_minus_988():
    mdp = make_mdp("three_policies")
    policies = distinct_policies(mdp, limit=100)
    # states 0 and 1 are the only choices; 2, 3 and 4 lead on whatever the action
    assert policies == [{0: 0, 1: 0}, {0: 0, 1: 1}, {0: 1}]
    values = [float(policy_evaluation(mdp, _as_table(mdp, p), 1.0)[0]) for p in policies]
    assert values == [3.0, 12.0, -988.0]
    # sampled, as the search scores them: every episode of a deterministic MDP scores the same
    tables = torch.stack([_as_table(mdp, p) for p in policies])
    env = make_env("three_policies", num_envs=3 * 4, seed=0)
    from tensordict.nn import TensorDictModule

    runner = TensorDictModule(lambda state: tables.repeat_interleave(4, 0)[torch.arange(12), state],
                              in_keys=["state"], out_keys=["action"])
    score, frames = scores(env, runner, settings=3, episodes=4, max_steps=10)
    assert score.tolist() == [3.0, 12.0, -988.0] and frames == 12 * 3
    # greedy on the first reward (+2 for down) is the worst; value iteration agrees with the best
    _, best = value_iteration(mdp, 1.0)
    assert best[0] == 0 and best[1] == 1


def test_enumeration_counts_each_behaviour_once_and_refuses_past_its_limit():
    chain = make_mdp("chain")  # A: left stays, right to B; B: left to A, right to C
    assert distinct_policies(chain, limit=10) == [{0: 0}, {0: 1, 1: 0}, {0: 1, 1: 1}]
    with pytest.raises(ValueError):
        distinct_policies(make_mdp("gridworld"), limit=4096)  # 4^9 ways through the nine cells


def test_the_sign_rule_moves_each_parameter_towards_its_best_average_by_hand():
    e = 0.1
    deltas = torch.tensor([[e, 0.0, e], [-e, e, 0.0], [0.0, -e, 0.0], [e, e, 0.0]], dtype=torch.float64)
    scores_ = torch.tensor([3.0, 1.0, 2.0, 5.0], dtype=torch.float64)
    averages = sign_averages(deltas, scores_)
    # theta_0: avg0 = 2 (test 2), avg+ = 4 (tests 0, 3), avg- = 1 (test 1)
    # theta_1: avg0 = 3 (test 0), avg+ = 3 (tests 1, 3), avg- = 2 (test 2): a tie with 0
    # theta_2: avg0 = 8/3 (tests 1-3), avg+ = 3 (test 0), no test had -e
    expected = torch.tensor([[2.0, 3.0, 8 / 3], [4.0, 3.0, 3.0], [1.0, 2.0, -torch.inf]], dtype=torch.float64)
    assert torch.equal(averages.isinf(), expected.isinf()) and torch.allclose(averages[:, :2], expected[:, :2])
    assert torch.allclose(averages[:2, 2], expected[:2, 2])
    step = hill_climbing_step(deltas, scores_, step=0.05, update="sign")
    assert step.tolist() == [0.05, 0.0, 0.05]  # up, kept (a tie keeps theta_i), up
    # Kohl & Stone's: A = (avg+ - avg-, 0, nothing to compare) = (3, 0, 0), scaled to length 0.05
    step = hill_climbing_step(deltas, scores_, step=0.05, update="normalized")
    assert torch.allclose(step, torch.tensor([0.05, 0.0, 0.0], dtype=torch.float64))


def test_perturbations_draw_minus_zero_and_plus_epsilon_alike():
    deltas = perturbations(50, 400, 0.3, torch.Generator().manual_seed(0))
    values, counts = deltas.unique(return_counts=True)
    assert torch.allclose(values, torch.tensor([-0.3, 0.0, 0.3], dtype=torch.float64))
    assert (counts - 20_000 / 3).abs().max() < 400  # 20,000 draws: a binomial's spread is ~67


def test_hill_climbing_a_softmax_table_climbs_to_the_optimal_return_of_a_known_mdp():
    """The deterministic gridworld (noise 0): the optimum from (1, 1) is known, 0.8 (five steps of
    -0.04, then +1). From the uniform policy, the search's policy climbs to it."""
    mdp = make_mdp("gridworld", noise=0.0)
    optimum = float(value_iteration(mdp, 1.0)[0][mdp.state_index((1, 1))])
    assert optimum == pytest.approx(0.8)
    tests, episodes = 16, 32
    env = make_env("gridworld", num_envs=tests * episodes, seed=0, noise=0.0)
    logits = LinearLogits(mdp.num_states, mdp.num_actions, bias=False, device="cpu")
    search, _ = make_policies(logits, env.action_spec_unbatched, "softmax")
    theta, generator = torch.zeros(logits.num_params, dtype=torch.float64), torch.Generator().manual_seed(0)

    def expected_return() -> float:
        probs = torch.softmax(theta.reshape(mdp.num_states, mdp.num_actions), -1)
        return float(policy_evaluation(mdp, probs, 1.0)[mdp.state_index((1, 1))])

    start = expected_return()
    torch.manual_seed(0)
    for _ in range(40):
        deltas = perturbations(theta.numel(), tests, 0.5, generator)
        logits.set(theta + deltas, copies=episodes)
        score, _ = scores(env, search, tests, episodes, max_steps=100)
        theta += hill_climbing_step(deltas, score, 0.5)
    assert start < -1.0  # the uniform policy wanders into the -1 and pays for its steps
    assert expected_return() > optimum - 0.1


@pytest.mark.slow
def test_policy_enumeration_from_the_cli_prints_the_decks_policies_and_keeps_the_best(tmp_path):
    run_dir = tmp_path / "enum"
    proc = run_cli("deeprl.train", "algo=policy_enumeration", "env=three_policies", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    assert ("  policy 1: 0 -> 1 -> 3 -> 5  mean return 3.00\n  policy 2: 0 -> 1 -> 4 -> 5  mean return 12.00  <- best\n"
            "  policy 3: 0 -> 2 -> 4 -> 5  mean return -988.00\n") in proc.stdout
    summary = read_summary(run_dir)
    assert [p["score"] for p in summary["policies"]] == [3.0, 12.0, -988.0] and summary["best_policy"] == 2
    assert summary["policy"]["0"] == "up" and summary["policy"]["1"] == "down"
    assert summary["eval_return_mean"] == 12.0 and summary["solved"] and summary["return_gap"] == 0.0
    assert [v for _, v in scalars(run_dir)["search/score"]] == [3.0, 12.0, -988.0]
    # the gridworld has too many to run: one line, nothing written
    proc = run_cli("deeprl.train", "algo=policy_enumeration", "env=gridworld", f"hydra.run.dir={tmp_path / 'grid'}")
    assert proc.returncode == 2 and proc.stderr.startswith("deeprl: error: algo.max_policies: gridworld has more than 4096")
    assert "Traceback" not in proc.stderr and not (tmp_path / "grid").exists()


@pytest.mark.slow
def test_hill_climbing_from_the_cli_on_the_gridworld_reaches_the_optimal_return_logs_and_resumes(tmp_path):
    run_dir = tmp_path / "hc"
    proc = run_cli("deeprl.train", "algo=hill_climbing", "env=gridworld", "algo.iterations=60", "progress=lines",
                   f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    assert "60 iterations x 16 settings x 64 episodes" in proc.stdout  # the tuned config's episodes
    first = read_summary(run_dir)
    assert first["iterations"] == 60 and first["return_gap"] < 0.05
    tags = scalars(run_dir)
    for tag in ("search/score_mean", "search/score_best", "search/step_norm", "search/expected_return",
                "eval/episode_return", "eval/optimal_action_fraction"):
        assert tag in tags, tag
    assert [step for step, _ in tags["search/score_mean"]] == list(range(1, 61))  # per iteration
    climbed = [v for _, v in tags["search/expected_return"]]
    assert climbed[0] < -0.5 and climbed[-1] > first["optimal_start_value"] - 0.1
    proc = run_cli("deeprl.train", f"resume={run_dir}", "algo.iterations=70")
    assert proc.returncode == 0, proc.stderr
    second = read_summary(run_dir)
    assert second["iterations"] == 70 and second["frames"] > first["frames"]


@pytest.mark.slow
def test_hill_climbing_a_linear_policy_solves_cartpole(tmp_path):
    run_dir = tmp_path / "cartpole"
    proc = run_cli("deeprl.train", "algo=hill_climbing", "env=cartpole", "algo.iterations=30", "eval.stop_on_solve=true",
                   f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["solve_frames"] is not None and summary["eval_return_mean"] >= 475
    assert len(summary["theta"]) == 10  # (4 observations + a bias) x 2 actions
