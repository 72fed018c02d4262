"""``python -m deeprl.bench``: its table's arithmetic and its refusal of a bad override (the runs
themselves are benchmarks, run by hand)."""

import subprocess
import sys

import pytest
from conftest import REPO, require

from deeprl.bench import markdown, provenance, summarise


def _row(framework, seed, t, budget=None):
    return {"framework": framework, "algo": "ppo", "seed": seed, "time_to_solve": t,
            "time_to_solve_no_eval": None if t is None else t - 0.5, "frames_to_solve": 8192,
            "final_eval": 500.0, "budget_train_seconds": budget, "peak_mib": 100.0 + seed}


def test_summary_gives_median_and_worst_and_the_ratio_to_sb3():
    rows = [_row("deeprl", s, t) for s, t in enumerate([1.0, 3.0, 2.0])]
    rows += [_row("sb3", s, t, budget=20.0) for s, t in enumerate([4.0, 8.0, 6.0])]
    summary = {s["framework"]: s for s in summarise(rows)}
    assert summary["deeprl"]["median_s"] == 2.0 and summary["deeprl"]["worst_s"] == 3.0
    assert summary["deeprl"]["median_no_eval_s"] == 1.5 and summary["deeprl"]["peak_mib"] == 102.0
    assert summary["sb3"]["median_s"] == 6.0 and summary["sb3"]["budget_train_s"] == 20.0
    table = markdown([], rows, list(summary.values()))
    assert "1/3.0 of SB3's time-to-solve" in table and "1/10.0 of SB3's full rl-zoo budget" in table


def test_the_summary_counts_the_first_solves_that_held():
    rows = [{**_row("deeprl", 0, 1.0), "unconfirmed_solves": 2}, _row("deeprl", 1, 2.0), _row("deeprl", 2, None)]
    summary = summarise(rows)[0]
    assert summary["held"] == "2/4"  # two confirmed solves, two first solves that a second evaluation refused
    assert "| 2/4 |" in markdown([], rows, [summary])


def test_a_solve_stops_the_run_only_once_a_second_evaluation_confirms_it(monkeypatch, capsys):
    import torch

    from deeprl.run import evaluator as spine
    from deeprl.train import resolve_config

    cfg = resolve_config(["eval.stop_on_solve=true", "eval.video=false", "eval.interval_frames=100"])
    means = iter([480.0, 460.0, 100.0, 490.0, 476.0])  # CartPole's bar is 475

    def evaluate_policy(env, policy, max_steps, first_episode=False, stop_requested=None):
        return torch.full((4,), next(means))

    class Run:
        resuming = False

        def log(self, *args):
            pass

        def wall_seconds(self):
            return 1.0

    monkeypatch.setattr(spine, "evaluate_policy", evaluate_policy)
    state = {"frames": 0}
    evaluator = spine.Evaluator(cfg, Run(), None, None, state)
    assert evaluator.maybe_evaluate(100) is False  # 480 passes, its confirmation 460 does not
    assert state["unconfirmed_solves"] == 1 and state["solve_frames"] is None
    assert "a second one on fresh episodes did not (460.00): training goes on" in capsys.readouterr().out
    assert evaluator.maybe_evaluate(200) is False  # 100: no solve
    assert evaluator.maybe_evaluate(300) is True  # 490, confirmed by 476
    assert state["solve_frames"] == 300 and state["unconfirmed_solves"] == 1


def test_an_unsolved_seed_leaves_no_median_or_worst():
    summary = summarise([_row("deeprl", 0, 1.0), _row("deeprl", 1, None)])[0]
    assert summary["solved"] == 1 and summary["median_s"] is None and summary["worst_s"] is None


@pytest.mark.slow
def test_a_bad_override_is_refused_in_one_line_before_any_run(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "deeprl.bench", "--sections", "solve", "--algos", "ppo",
                           "--no-sb3", "--out", str(tmp_path), "--", "algo.epochz=4"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert proc.stderr.strip().splitlines()[-1].startswith("deeprl.bench: algo=ppo: algo.epochz")
    assert "Traceback" not in proc.stderr
    assert not any(tmp_path.rglob("summary.json"))


def test_an_algorithm_the_task_does_not_compare_is_refused_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "deeprl.bench", "--sections", "solve", "--task", "pendulum",
                           "--algos", "dqn", "--no-sb3", "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].endswith(
        "error: --algos: dqn not compared on pendulum; expected some of ppo, sac, td3")
    assert not any(tmp_path.rglob("summary.json"))


def test_every_compared_pair_has_rl_zoo_hyperparameters_for_sb3():
    from deeprl.bench import RL_ZOO, TASKS, _solved_return

    assert {(a, t) for t, task in TASKS.items() for a in task["algos"]} == set(RL_ZOO)
    assert (_solved_return("cartpole"), _solved_return("pendulum")) == (475.0, -200.0)


def test_each_compared_algorithm_has_its_sb3_class():
    require("bench")
    from deeprl.bench import TASKS, baseline_class

    # SB3 has no Rainbow: sb3-contrib's QR-DQN, with rl-zoo's qrdqn.yml, is its baseline
    assert [baseline_class(a, "cartpole").__name__ for a in TASKS["cartpole"]["algos"]] == ["PPO", "DQN", "QRDQN"]


def test_cartpole_without_velocities_is_recurrent_ppo_beside_recurrent_ppo_on_the_same_observations():
    require("bench")
    import numpy as np
    from stable_baselines3.common.env_util import make_vec_env

    from deeprl.bench import RL_ZOO, TASKS, _eval_interval, _load, _solved_return, baseline_class, task_overrides
    from deeprl.train import resolve_config

    assert baseline_class("recurrent_ppo", "cartpole_novel").__name__ == "RecurrentPPO"
    assert RL_ZOO[("recurrent_ppo", "cartpole_novel")]["policy"] == "MlpLstmPolicy"
    cfg = resolve_config(["algo=recurrent_ppo", *task_overrides("cartpole_novel")])  # deeprl's side: the pomdp config
    assert cfg.env.name == "cartpole" and cfg.env.velocities is False and cfg.algo.recurrent == "gru"
    assert (_solved_return("cartpole_novel") == 475.0
            and _eval_interval("recurrent_ppo", "cartpole_novel") == cfg.eval.interval_frames)
    sb3_env = make_vec_env("CartPole-v1", n_envs=2, seed=0, wrapper_class=_load(TASKS["cartpole_novel"]["wrapper"]))
    assert sb3_env.observation_space.shape == (2,)  # SB3's copies observe [x, theta] too
    observation = sb3_env.reset()
    state = np.stack([np.asarray(env.unwrapped.state) for env in sb3_env.envs])
    np.testing.assert_allclose(observation, state[:, [0, 2]], rtol=1e-6)


def test_a_results_file_says_its_command_date_machine_and_versions():
    measured = provenance(["--sections", "solve", "--seeds", "0", "1"])
    assert measured["command"] == "python -m deeprl.bench --sections solve --seeds 0 1"
    assert measured["date"][:2] == "20" and "CPU cores" in measured["machine"]
    assert measured["versions"].startswith("torch ") and "torchrl " in measured["versions"]


def test_the_floor_counts_rl_zoos_gradient_steps_by_sb3s_rules(monkeypatch):
    """benchmarks/rl_zoo_floor.py: the gradient steps rl-zoo's hyperparameters make over its budget,
    counted by hand from hyperparams/<algo>.yml and SB3's rules."""
    monkeypatch.syspath_prepend(str(REPO / "benchmarks"))
    from rl_zoo import PAIRS
    from rl_zoo_floor import gradient_steps

    counts = {name: gradient_steps(pair) for name, pair in PAIRS.items()}
    assert counts["dqn-Acrobot-v1"] == 100_000  # train_freq 4, gradient_steps -1: 4 per 4 frames, from frame 0
    assert counts["dqn-MountainCar-v0"] == (120_000 - 1_000) // 16 * 8  # 8 every 16 frames after 1,000
    assert counts["ppo-LunarLander-v3"] == 61 * 4 * 256  # 61 rollouts of 16 x 1024, 4 epochs of minibatches of 64
    assert counts["ppo-MountainCarContinuous-v0"] == 2_500 * 10  # rollouts of 8 frames: one minibatch, 10 epochs
    assert counts["ppo-MiniGrid-DoorKey-5x5-v0"] == 97 * 10 * 16  # 97 rollouts of 8 x 128, minibatches of 64
    assert counts["sac-LunarLanderContinuous-v3"] == 490_000  # one per frame after 10k random ones
    assert counts["td3-MountainCarContinuous-v0"] == 299_900  # SB3's learning_starts 100
