"""Tabular algorithms and deep agents on course envs through `python -m deeprl.train`."""

import pytest
from conftest import TINY, read_summary, run_cli, scalars

from deeprl.config import ConfigError
from deeprl.train import resolve_config


def _images(run_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run_dir / "tb"), size_guidance={"images": 0})
    acc.Reload()
    return acc.Tags()["images"]


@pytest.mark.slow
def test_value_iteration_prints_the_grid_and_draws_it(tmp_path):
    run_dir = tmp_path / "vi"
    proc = run_cli("deeprl.train", "algo=value_iteration", "env=gridworld", "env.living_reward=0.0", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    # the header says what it does: it plans, it collects no frames (as its last line says)
    header = "deeprl: value_iteration on gridworld, seed 0, planning with the model (no frames: total_frames is not used)"
    assert any(line.startswith(header) for line in proc.stdout.splitlines()), proc.stdout
    assert "over 20 episodes (0 frames, " in proc.stdout
    # the deck's converged values, laid out as the grid (top row first)
    assert "  0.64   0.74   0.85   1.00\n  0.57   ####   0.57  -1.00\n  0.49   0.43   0.48   0.28" in proc.stdout
    summary = read_summary(run_dir)
    assert summary["optimal_action_fraction"] == 1.0 and summary["solved"] and summary["return_gap"] == 0.0
    assert summary["utilities"]["(3, 3)"] == pytest.approx(0.85, abs=0.005)
    assert summary["policy"]["(1, 1)"] == "up" and "(4, 3)" not in summary["policy"]
    assert (run_dir / "values.png").stat().st_size > 1000
    assert "figures/values" in _images(run_dir)
    tags = scalars(run_dir)
    assert tags["plan/max_change"][-1][1] < 1e-10 and tags["plan/start_value"][-1][1] == pytest.approx(0.49, abs=0.005)
    assert any((run_dir / "checkpoints").iterdir())


@pytest.mark.slow
def test_qlearning_run_learns_logs_and_resumes(tmp_path):
    run_dir = tmp_path / "q"
    args = ["algo=qlearning", "env=gridworld", "total_frames=40000", "eval.interval_frames=20000",
            "checkpoint.interval_frames=10000", "progress=lines", f"hydra.run.dir={run_dir}"]
    proc = run_cli("deeprl.train", *args)
    assert proc.returncode == 0, proc.stderr
    assert "policy:" in proc.stdout and "greedy policy: optimal in" in proc.stdout
    first = read_summary(run_dir)
    assert first["frames"] == 40192  # whole batched steps of 256 copies
    tags = scalars(run_dir)
    for tag in ("train/episode_return", "train/epsilon", "loss/td", "eval/optimal_action_fraction", "eval/return_gap"):
        assert tag in tags, tag
    # resume continues the same Q table and frame count
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=80000")
    assert proc.returncode == 0, proc.stderr
    assert f"resumed {run_dir} at 40192 frames" in proc.stdout
    second = read_summary(run_dir)
    assert second["frames"] == 80128 and second["optimal_action_fraction"] >= first["optimal_action_fraction"] - 0.12


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["due", "adp", "td0"])
def test_passive_methods_estimate_the_policy_values(tmp_path, algo):
    run_dir = tmp_path / algo
    proc = run_cli("deeprl.train", f"algo={algo}", "env=five_state", "algo.gamma=1.0", "total_frames=20000",
                   f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["exact_utilities"]["C"] == pytest.approx(4.0)
    assert summary["utilities"]["C"] == pytest.approx(4.0, abs=0.3)
    assert summary["utility_max_error"] < 0.3
    assert "eval/utility_rmse" in scalars(run_dir)


@pytest.mark.slow
@pytest.mark.parametrize("selection, shown", [("epsilon_greedy", "epsilon_greedy (epsilon=0.1)"), ("ucb", "ucb (c=2.0)"),
                                              ("softmax", "softmax (temperature=1.0)"), ("greedy", "greedy")])
def test_bandit_testbed_run(tmp_path, selection, shown):
    run_dir = tmp_path / "bandit"
    proc = run_cli("deeprl.train", "algo=bandit", "env=bandit10", "algo.runs=200", "algo.steps=300",
                   f"algo.selection={selection}", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    # the header's budget is what it plays, and each selection shows its own parameter
    header = "deeprl: bandit on bandit10, seed 0, 200 runs x 300 pulls (60000 frames), device cpu"
    assert any(line.startswith(header) for line in proc.stdout.splitlines()), proc.stdout
    assert f"\n{shown} over 200 runs x 300 steps: average reward" in proc.stdout
    assert "(60000 frames, " in proc.stdout.splitlines()[-1]
    summary = read_summary(run_dir)
    assert summary["eval_episodes"] == 200 and 0.0 < summary["optimal_action_last"] <= 1.0
    tags = scalars(run_dir)
    assert len(tags["train/avg_reward"]) == 300 and "figures/arms" in _images(run_dir)
    assert (run_dir / "arms.png").is_file()


@pytest.mark.slow
def test_dqn_on_the_gridworld_reports_its_distance_to_the_optimum(tmp_path):
    run_dir = tmp_path / "dqn"
    proc = run_cli("deeprl.train", "algo=dqn", "env=gridworld", *[t for t in TINY if not t.startswith("env.num_envs")],
                   "env.num_envs=4", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert 0.0 <= summary["optimal_action_fraction"] <= 1.0 and summary["return_gap"] is not None
    assert set(summary["policy"]) == {str(c) for c in [(1, 1), (2, 1), (3, 1), (4, 1), (1, 2), (3, 2), (1, 3), (2, 3), (3, 3)]}
    assert "eval/optimal_action_fraction" in scalars(run_dir)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["algo=qlearning", "env=cartpole"], "env: qlearning needs a tabular course env"),
        (["algo=bandit", "env=gridworld"], "env: the bandit testbed runs on env=bandit10, got 'gridworld'"),
        (["algo=qlearning", "env=gridworld", "algo.alpha=-0.1"], "algo.alpha: expected a number in (0, 1], got -0.1"),
        (["algo=value_iteration", "env=gridworld", "algo.gamma=1.2"], "algo.gamma: expected a number in [0, 1], got 1.2"),
        (["algo=value_iteration", "env=gridworld", "env.noise=1.5"], "env.noise: expected a probability in [0, 1], got 1.5"),
        (["algo=value_iteration", "env=gridworld", "env.start=[2,2]"], "env.start: expected a cell"),
        (["algo=linear_q", "env=taxi"], "algo.features: 'grid' needs a grid env"),
        (["algo=sarsa", "env=gridworld", "algo.selection=ucb"], "algo.selection: expected one of epsilon_greedy"),
    ],
)
def test_tabular_config_errors(overrides, message):
    with pytest.raises(ConfigError) as err:
        resolve_config(overrides)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_bad_env_value_from_the_cli_is_one_line(tmp_path):
    proc = run_cli("deeprl.train", "algo=value_iteration", "env=gridworld", "env.noise=2", f"hydra.run.dir={tmp_path / 'x'}")
    assert proc.returncode == 2
    assert proc.stderr.strip() == "deeprl: error: env.noise: expected a probability in [0, 1], got 2"
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
@pytest.mark.parametrize("algo, env, overrides, optimal, gap", [
    ("policy_iteration", "gridworld", [], 1.0, 0.0),
    # on-policy, GLIE from (1, 1): the start's route is optimal, states off it may not be
    # (benchmarks/results/course-2026-12-13.md: 89 / 78 / 100% of states, return gap 0.0046 / 0.0046 / 0)
    ("sarsa", "gridworld", [], 0.75, 0.01),           # tuned: configs/tuned/sarsa-gridworld.yaml
    ("expected_sarsa", "gridworld", [], 0.75, 0.01),  # tuned: configs/tuned/expected_sarsa-gridworld.yaml
    ("linear_q", "gridworld", ["total_frames=20000"], 0.0, None),  # (1, x, y) per action cannot represent pi*
    ("qlearning", "goal_grid", ["total_frames=20000", "algo.alpha_schedule=constant"], 1.0, 0.0),
])
def test_each_tabular_learner_trains_from_the_cli(tmp_path, algo, env, overrides, optimal, gap):
    run_dir = tmp_path / algo
    proc = run_cli("deeprl.train", f"algo={algo}", f"env={env}", *overrides, f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    assert "greedy policy: optimal in" in proc.stdout
    summary = read_summary(run_dir)
    assert summary["algo"] == algo and summary["optimal_action_fraction"] >= optimal
    assert gap is None or summary["return_gap"] <= gap
    assert (run_dir / "values.png").is_file() and "figures/values" in _images(run_dir)
    assert any((run_dir / "checkpoints").iterdir())
    tags = scalars(run_dir)
    assert "eval/optimal_action_fraction" in tags and ("plan/policy_changes" in tags or "loss/td" in tags)


def test_the_td_learners_start_from_algo_initial_value():
    """``algo.initial_value`` is the table the learner starts from (optimism: > 0), in every state's
    actions A(s); the recycling robot's full battery has no recharge, worth -inf."""
    import torch

    from deeprl.algos import algorithms

    cfg = resolve_config(["algo=sarsa", "env=gridworld", "algo.initial_value=2.0"])
    cls = algorithms()["sarsa"]
    env, _ = cls.make_envs(cfg)
    assert torch.equal(cls(cfg, env).tables.Q, torch.full_like(cls(cfg, env).tables.Q, 2.0))
    cfg = resolve_config(["algo=qlearning", "env=recycling", "total_frames=640", "algo.initial_value=1.0"])
    env, _ = algorithms()["qlearning"].make_envs(cfg)
    from deeprl.tabular import td_control

    agent = algorithms()["qlearning"](cfg, env)
    learner = {"Q": agent.tables.Q, "N": agent.tables.N, "frames": 0, "episodes": 0}
    td_control(env, "qlearning", 640, gamma=0.9, state=learner)
    assert agent.tables.Q[0, 2] == -torch.inf and agent.tables.N[0, 2] == 0 and torch.isfinite(agent.tables.Q[1]).all()
