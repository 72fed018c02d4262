"""GAIL (deep inverse RL, *Module 4*, 4.7): the discriminator's loss and the rewards it gives, its
update, PPO on its reward, and from the CLI, its demonstrations kept in the run directory."""

import math

import pytest
import torch
from conftest import read_summary, run_cli, scalars
from tensordict import TensorDict

from deeprl.algos.experts import load_demonstrations, record, save_demonstrations
from deeprl.algos.gail import discriminator_loss, gail_reward
from deeprl.envs import make_env

SMALL_NET = ["network.hidden_sizes=[16]"]
PPO_TINY = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=64", "algo.minibatch_size=32", "algo.epochs=1",
            "eval.episodes=2", "eval.interval_frames=128", "checkpoint.interval_frames=128", "eval.video=false",
            "progress=lines", "algo.discriminator_steps=2", "algo.discriminator_batch=16"]


def test_the_discriminator_loss_is_the_cross_entropy_of_expert_against_policy():
    """Expert steps are labelled 1 and the policy's 0: torch's binary cross-entropy on the logits is
    the oracle, and by hand a logit of 0 costs log 2 on each side."""
    expert, policy = torch.tensor([1.5, -0.5, 0.0]), torch.tensor([0.3, -2.0])
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    oracle = bce(expert, torch.ones(3)) + bce(policy, torch.zeros(2))
    assert discriminator_loss(expert, policy).item() == pytest.approx(oracle.item(), rel=1e-6)
    assert discriminator_loss(torch.zeros(1), torch.zeros(1)).item() == pytest.approx(2 * math.log(2))


def test_the_rewards_are_minus_log_one_minus_d_and_the_logit():
    f = torch.tensor([-3.0, 0.0, 2.0])
    d = torch.sigmoid(f)
    assert torch.allclose(gail_reward(f, "positive"), -torch.log(1 - d), atol=1e-6)
    assert (gail_reward(f, "positive") > 0).all()  # never below 0: the survival bonus
    assert torch.allclose(gail_reward(f, "logit"), torch.log(d) - torch.log(1 - d), atol=1e-5)


def _agent(tmp_path, *overrides):
    from deeprl.algos import catalogue
    from deeprl.algos.gail import GAIL
    from deeprl.config.composition import compose

    cfg = compose(["algo=gail", "env=cartpole", "env.num_envs=4", f"algo.demonstrations={tmp_path}", *SMALL_NET,
                   *overrides], catalogue())
    env, _ = GAIL.make_envs(cfg)
    return GAIL(cfg, env), env


def test_the_discriminator_learns_to_tell_the_expert_from_the_policy_and_ppo_is_trained_on_its_reward(tmp_path):
    """Expert observations near +1, the policy's near -1: after its steps D tells them apart, and the
    batch's reward is D's (the env's reward is not read), lower on the policy's steps than on the expert's."""
    agent, env = _agent(tmp_path, "algo.discriminator_steps=200", "algo.discriminator_lr=0.01")
    data = env.rollout(16, agent.actor, break_when_any_done=False)
    data["observation"] = data["observation"].clamp(-0.1, 0.1) - 1
    data["next", "reward"] = torch.full_like(data["next", "reward"], 1e6)
    agent.expert = TensorDict({"observation": torch.randn(100, 4) * 0.1 + 1,
                               "action": torch.nn.functional.one_hot(torch.randint(2, (100,)), 2)}, batch_size=[100])
    agent.update_discriminator(data)
    assert agent.scalars["train/expert_accuracy"] == 1.0 and agent.scalars["train/policy_accuracy"] == 1.0
    reward = agent.training_reward(data)
    assert reward.shape == data["next", "reward"].shape
    with torch.no_grad():
        hand = torch.nn.functional.softplus(agent.logits(data["observation"], data["action"]))
        expert_reward = gail_reward(agent.logits(agent.expert["observation"], agent.expert["action"]), "positive")
    assert torch.allclose(reward.squeeze(-1), hand)
    assert reward.max() < expert_reward.min()


@pytest.fixture(scope="module")
def demonstrations(tmp_path_factory):
    """Two episodes of random actions on the torch CartPole, in the demonstrations' format."""
    torch.manual_seed(0)
    return save_demonstrations(record(make_env("cartpole", num_envs=2, seed=0), None, 500),
                               tmp_path_factory.mktemp("demos") / "demonstrations")


def test_gail_trains_from_the_cli_keeps_its_demonstrations_and_resumes_from_them(tmp_path, demonstrations):
    import shutil

    run = tmp_path / "gail"
    proc = run_cli("deeprl.train", "algo=gail", "env=cartpole", f"algo.demonstrations={demonstrations}", *PPO_TINY,
                   *SMALL_NET, f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    assert (load_demonstrations(run / "demonstrations") == load_demonstrations(demonstrations)).all()
    logged = scalars(run)
    for tag in ("train/discriminator_loss", "train/expert_accuracy", "train/policy_accuracy", "train/gail_reward",
                "train/episode_return", "eval/episode_return"):
        assert tag in logged, tag
    assert read_summary(run)["frames"] == 256
    shutil.rmtree(demonstrations.parent / "moved", ignore_errors=True)
    moved = shutil.move(demonstrations, demonstrations.parent / "moved")  # the resume reads the run's own copy
    try:
        proc = run_cli("deeprl.train", f"resume={run}", "total_frames=384")
    finally:
        shutil.move(moved, demonstrations)
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run)["frames"] == 384


def test_demonstrations_that_do_not_fit_are_one_line(tmp_path, demonstrations):
    pendulum = save_demonstrations(record(make_env("pendulum", num_envs=1, seed=0), None, 5), tmp_path / "pendulum")
    for extra, line in (([], "algo.demonstrations: expected a directory of demonstrations (python -m deeprl.evaluate "
                             "RUN --record), got null"),
                        ([f"algo.demonstrations={pendulum}"], "algo.demonstrations: expected observations of shape (4,)")):
        proc = run_cli("deeprl.train", "algo=gail", "env=cartpole", *PPO_TINY, *SMALL_NET, *extra,
                       f"hydra.run.dir={tmp_path / 'run'}")
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith(f"deeprl: error: {line}") and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_gail_from_a_ppo_experts_recorded_episodes_solves_cartpole(tmp_path):
    """PPO's expert, 10 of its episodes recorded, then GAIL on them: the final evaluation solves the
    task by the true reward, which GAIL never trained on. (Its positive reward pays for surviving as
    CartPole's own does, so this checks that the pieces train together; the figure that GAIL imitates
    is Pendulum's, in benchmarks/results/.)"""
    expert, run = tmp_path / "expert", tmp_path / "gail"
    proc = run_cli("deeprl.train", "algo=ppo", "env=cartpole", "eval.video=false", f"hydra.run.dir={expert}")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("deeprl.evaluate", str(expert), "--episodes", "10", "--record")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("deeprl.train", "algo=gail", "env=cartpole", "seed=1", "eval.video=false",
                   f"algo.demonstrations={expert / 'demonstrations'}", f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run)["eval_return_mean"] >= 475
